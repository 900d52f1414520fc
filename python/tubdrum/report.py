"""The HTML report: one self-contained page (images embedded as data URIs, no network access).

Sections: the machine's data and assumptions, matrices, modes, Campbell diagram and critical
speeds, response curves at every probe, support forces, a run-up through resonance, and the
audit with its drawing. Every user-supplied string is escaped. A section whose analysis fails is
shown as a failure with its message (never silently dropped), and ``write_report`` says so.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import time
from pathlib import Path

import numpy as np

from .errors import TubdrumError
from . import errors, fmt
from .units import COORDINATE_LABELS

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#1b2631;line-height:1.45}
h1{font-size:1.7em;margin-bottom:.1em}h2{border-bottom:2px solid #1f4e79;padding-bottom:.2em;margin-top:2em;color:#1f4e79}
.sub{color:#566573;margin-top:0}table{border-collapse:collapse;margin:.6em 0;font-size:.92em}
td,th{border:1px solid #d5d8dc;padding:.25em .6em;text-align:right}th{background:#eaf2f8}td.l,th.l{text-align:left}
img{max-width:100%;height:auto;border:1px solid #e5e8e8;margin:.4em 0}.fail{background:#fdedec;border-left:4px solid #c0392b;padding:.5em 1em}
.pass{color:#1e8449;font-weight:600}.miss{color:#c0392b;font-weight:600}.note{background:#fef9e7;border-left:4px solid #d4ac0d;padding:.5em 1em}
pre{background:#f4f6f7;padding:.6em;overflow-x:auto;font-size:.85em;white-space:pre-wrap}.kpi{display:flex;gap:1em;flex-wrap:wrap}.kpi div{background:#eaf2f8;padding:.6em 1em;border-radius:6px}
.kpi b{display:block;font-size:1.3em;color:#1f4e79}
"""


def _esc(s) -> str:
    return html.escape(str(s), quote=True)


def _fig_to_data_uri(fig) -> str:
    from .plotting import pyplot

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    pyplot().close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _img(fig, alt) -> str:
    return f'<img src="{_fig_to_data_uri(fig)}" alt="{_esc(alt)}">'


def _table(header, rows, left_cols=1) -> str:
    out = ["<table><tr>"]
    out += [f'<th class="{"l" if i < left_cols else ""}">{_esc(h)}</th>' for i, h in enumerate(header)]
    out.append("</tr>")
    for r in rows:
        out.append("<tr>" + "".join(f'<td class="{"l" if i < left_cols else ""}">{_esc(v)}</td>' for i, v in enumerate(r)) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _matrix_table(a, name) -> str:
    labels = list(COORDINATE_LABELS)
    tiny = 1e-12 * float(np.abs(a).max() or 1.0)
    rows = [[labels[i]] + [f"{(v if abs(v) > tiny else 0.0):.4g}" for v in a[i]] for i in range(6)]
    return f"<h4>{_esc(name)}</h4>" + _table([""] + labels, rows)


def top_speed(m) -> float:
    return m.speed_range[1]


def response_speeds(m, n=1201):
    lo, hi = m.speed_range
    return np.linspace(max(lo, hi * 1e-3), hi, n)


def demo_summary(m) -> dict:
    """The figures `tubdrum demo` prints: natural frequencies, critical speeds, the peak front-edge
    amplitude (largest single-direction 0-peak amplitude, refined between grid speeds; the audit's
    figure is the orbit's semi-major axis, also shown) and the audit verdicts, with a text rendering."""
    um = m.undamped_modes()
    speeds = response_speeds(m)
    cb = m.campbell(np.linspace(0.0, top_speed(m), 401))
    crit = np.asarray(cb.critical_speeds)
    probe = next(iter(m.probes), None)
    point = probe if probe is not None else [0.0, 0.0, 0.0]
    r = m.unbalance_response(speeds)
    pk, pw = r.peak_amplitudes(point)  # (3,) refined largest single-direction 0-peak amplitudes
    j = int(np.argmax(pk))
    axis = "xyz"[j]
    top = np.abs(r.at(point))[-1, j]
    au = m.audit()
    where = probe or "tub centre"
    lines = [f"tubdrum demo — {m.name}", ""]
    lines.append(f"  mass {fmt.num(m.total_mass, 1)} kg, {len(m.support_names)} supports, speed range "
                 f"{fmt.num(m.speed_range_rpm[0], 0)}–{fmt.num(m.speed_range_rpm[1], 0)} rpm")
    lines.append("  natural frequencies (undamped, at rest): "
                 + ", ".join(fmt.num(f, 2) for f in um.frequencies_hz) + " Hz")
    lines.append("  critical speeds (1x unbalance): " + (", ".join(fmt.num(w * 30 / np.pi, 0) for w in crit) or "none") + " rpm")
    lines.append(f"  peak amplitude at {where} (largest single-direction 0-peak amplitude, {axis}): {fmt.mm(pk[j])} "
                 f"at {fmt.num(pw[j] * 30 / np.pi, 0)} rpm; {fmt.mm(top)} at {fmt.num(speeds[-1] * 30 / np.pi, 0)} rpm")
    lines.append(f"  peak orbit semi-major axis at {au.probe} (the audit's measure, worst direction of the orbit ellipse): "
                 f"{fmt.mm(au.peak_amplitude_m)} at {fmt.num(au.peak_amplitude_speed * 30 / np.pi, 0)} rpm")
    lines.append("  layout audit (the paper's requirements):")
    for rule in au.rules:
        lines.append(f"    [{'pass' if rule.passed else 'MISS'}] {rule.name}: {_fmt_rule_value(rule.value, rule)} "
                     f"(limit {_fmt_rule_value(rule.limit, rule)})")
    warnings = list(dict.fromkeys(r.warnings + au.warnings))
    lines += [f"  warning: {w}" for w in warnings]
    return {
        "name": m.name,
        "natural_frequencies_hz": um.frequencies_hz.tolist(),
        "critical_speeds_rpm": (crit * 30 / np.pi).tolist(),
        "peak_amplitude_mm": float(pk[j] * 1e3),
        "peak_amplitude_measure": "largest single-direction 0-peak amplitude, refined between grid speeds",
        "peak_amplitude_point": where,
        "peak_amplitude_direction": axis,
        "peak_at_rpm": float(pw[j] * 30 / np.pi),
        "peak_orbit_semi_major_axis_mm": float(au.peak_amplitude_m * 1e3),
        "peak_orbit_point": au.probe,
        "peak_orbit_at_rpm": float(au.peak_amplitude_speed * 30 / np.pi),
        "audit": [{"rule": r_.name, "passed": bool(r_.passed)} for r_ in au.rules],
        "warnings": warnings,
        "text": "\n".join(lines),
    }


class _Report:
    def __init__(self, m, progress):
        self.m = m
        self.parts: list[str] = []
        self.failures: list[str] = []
        self.warnings: list[str] = []
        self.bar = None
        if progress:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=7, desc="report", unit="section", leave=False)
            except ImportError:
                self.bar = None

    def section(self, title, build):
        self.parts.append(f"<h2>{_esc(title)}</h2>")
        try:
            self.parts.append(build(self.warnings))
        except (errors.TubdrumError, ArithmeticError, ValueError) as e:
            self.failures.append(f"{title}: {e}")
            self.parts.append(f'<div class="fail">This section could not be computed: {_esc(e)}</div>')
        if self.bar is not None:
            self.bar.update(1)


def _machine_section(m, warnings=None) -> str:
    d = m.to_dict()
    out = ['<div class="kpi">']
    out.append(f"<div>total mass<b>{fmt.num(m.total_mass, 1)} kg</b></div>")
    out.append(f"<div>supports<b>{len(m.support_names)}</b></div>")
    lo, hi = m.speed_range_rpm
    out.append(f"<div>speed range<b>{fmt.num(lo, 0)}–{fmt.num(hi, 0)} rpm</b></div>")
    unb = d.get("unbalance", [])
    # U = amount, or mass·radius: the core's resolved amounts, not the file's `amount` keys alone
    total_u = sum(float(u[0]) for u in m._info["unbalances"])
    out.append(f"<div>unbalance<b>{fmt.num(total_u * 1e3, 0)} g·m ({len(unb)} plane{'' if len(unb) == 1 else 's'})</b></div></div>")
    tub, drum = d["tub"], d["drum"]
    rows = [["tub mass", f"{tub['mass']} kg"], ["tub inertia", f"{tub['inertia']} kg·m²"],
            ["drum mass", f"{drum['mass']} kg"], ["drum inertia", f"{drum.get('inertia', {})} kg·m²"],
            ["drum axis (x_D, z_D)", f"{drum.get('axis', [0.0, 0.0])} m"], ["drum centre y_D", f"{drum.get('center', 0.0)} m"]]
    out.append(_table(["quantity", "value"], rows, left_cols=2))
    srows = []
    for kind, key in (("spring", "stiffness"), ("damper", "damping")):
        for i, e in enumerate(d.get(kind, [])):
            # a friction damper: the slider and mount, with the dashpot (optional) beside them
            const = ", ".join(f"{k} {e[k]}" for k in (key, "friction", "mount_stiffness") if k in e) or f"{key} 0"
            if "components" in e:
                how = f"components {e['components']}"
            elif "anchor" in e:
                how = f"{const}, anchor {e['anchor']}"
            else:
                how = (f"{const}, χ = {e.get('angle_deg')}°, splay {e.get('splay', 1.0):+g}, "
                       f"φ = {e.get('rotation_deg', 0.0)}°")
            lat = e.get("lateral_" + key)
            if lat:
                how += f", lateral {lat}"
            srows.append([e.get("name", f"{kind}[{i}]"), kind, f"{e['attach']}", how, e.get("projection", "tensor")])
    out.append(_table(["name", "kind", "attach [m]", "definition (SI)", "projection"], srows, left_cols=5))
    prow = [[n, f"{p.tolist()}"] for n, p in m.probes.items()]
    if prow:
        out.append(_table(["probe", "point [m]"], prow, left_cols=2))
    notes = ["Linear model about the static equilibrium (gravity not in the equations); small rotations in the "
             "Cardan convention of the theory manual (docs/theory.md, 'Frame and coordinates'); amplitudes are 0-to-peak unless labelled otherwise."]
    if m.uses_paper_projection:
        notes.append("Some elements use the paper's projections (projection = \"paper\"), kept to reproduce its "
                     "figures; they are not a rotation of one stiffness tensor.")
    if "assumed" in (m.name or "") or "reference" in (m.name or ""):
        notes.append("The paper does not publish the machine's geometry: the reference machine's attachment "
                     "points, inertias, door bellows and probe are assumed values typical of a 60 cm front loader.")
    out.append('<div class="note">' + "<br>".join(_esc(n) for n in notes) + "</div>")
    return "".join(out)


def _static_section(m, warnings=None) -> str:
    """With gravity or preload: the static equilibrium the linear analyses linearise about."""
    st = m.static_equilibrium()
    q = st.q
    rows = [["x, y, z [mm]", ", ".join(fmt.num(v * 1e3, 2) for v in q[:3])],
            ["α, β, γ [mrad]", ", ".join(fmt.num(v * 1e3, 3) for v in q[3:])],
            ["sag of the centre of mass [mm]", fmt.num(st.sag * 1e3, 2)]]
    names = m.support_names
    for i, t in enumerate(st.tensions):
        share = st.weight_shares[i]
        share_txt = "" if not np.isfinite(share) else f" ({share:.1%} of the weight)"
        if np.isfinite(t):
            rows.append([f"tension of {names[i]} [N]", fmt.num(t, 1) + share_txt])
        elif np.isfinite(share) and share != 0:
            rows.append([f"{names[i]} carries", f"{share:.1%} of the weight"])
    return (f"<p>Gravity {fmt.num(m.gravity, 3)} m/s²: the tub's rest position, the stable minimum of the exact "
            "potential (spring tensions along their current directions, shear and component stiffnesses, weights), "
            "found by continuation in the load from g = 0. Every linear result below (matrices, modes, Campbell "
            "diagram, response, audit) is linearised about it; A includes the tensions' pendulum stiffness and the "
            "weights acting on the turned tub (A_geometric).</p>" + _table(["quantity", "value"], rows, 1)
            + _matrix_table(st.A_geometric, "A_geometric, the part of A due to gravity and tension (N/m, N, N·m)"))


def _matrices_section(m, warnings=None) -> str:
    mat = m.matrices()
    g1 = m.matrices(speed=1.0).G
    return (_matrix_table(mat.M, "M (kg, kg·m, kg·m²)") + _matrix_table(mat.A, "A (N/m, N, N·m)")
            + _matrix_table(mat.D, "D (N·s/m, N·s, N·m·s)") + _matrix_table(g1, "G per unit speed, G(ω)/ω (kg·m²)"))


def _modes_section(m, warnings=None) -> str:
    um = m.undamped_modes()
    rows = [[k + 1, f"{f:.4f}", f"{60 * f:.1f}", dom, "rigid body" if rb else ""]
            for k, (f, dom, rb) in enumerate(zip(um.frequencies_hz, um.dominant_coordinates(), um.rigid_body))]
    about = "about the static equilibrium" if m.has_static_load else "at rest"
    out = f"<p>Undamped modes {about}, A φ = λ M φ:</p>" + _table(["mode", "f [Hz]", "f [rpm]", "dominant", ""], rows, 1)
    out += _img(um.plot(), "undamped mode shapes")
    cm = m.modes(top_speed(m))
    out += f"<p>Damped gyroscopic modes at the top speed {m.speed_range_rpm[1]:.0f} rpm:</p><pre>{_esc(cm.table())}</pre>"
    out += f"<p>Connectivity (how strongly the six motions are coupled):</p><pre>{_esc(m.connectivity().table())}</pre>"
    return out


def _campbell_section(m, warnings=None) -> str:
    cb = m.campbell(np.linspace(0.0, top_speed(m), 401))
    out = _img(cb.plot(), "Campbell diagram")
    rows = []
    for c in getattr(cb, "critical", []) or []:
        rows.append([f"{c.speed * 30 / np.pi:.1f}", f"{c.speed / (2 * np.pi):.3f}", c.mode + 1, c.whirl, fmt.num(c.damping_ratio, 3)])
    if rows:
        out += _table(["critical speed [rpm]", "[Hz]", "mode", "whirl", "ζ"], rows, 0)
    else:
        out += "<p>Critical speeds [rpm]: " + _esc(", ".join(f"{w * 30 / np.pi:.1f}" for w in cb.critical_speeds)) + "</p>"
    return out


def _response_section(m, warnings) -> str:
    r = m.unbalance_response(response_speeds(m))
    warnings += r.warnings
    out = []
    probes = list(m.probes) or [[0.0, 0.0, 0.0]]
    for p in probes:
        out.append(_img(r.plot(p), f"response at {p}"))
        amp = np.abs(r.at(p))
        pk, pw = r.peak_amplitudes(p)
        rows = []
        for j, ax in enumerate("xyz"):
            rows.append([ax, fmt.num(pk[j] * 1e3, 3), fmt.num(pw[j] * 30 / np.pi, 0), fmt.num(amp[-1, j] * 1e3, 3)])
        out.append(_table([f"{p}", "peak [mm] (0-peak, refined)", "at [rpm]", "at top speed [mm]"], rows, 1))
    out.append(_img(r.plot("total_force", title="Total force transmitted to the cabinet"), "total support force"))
    f = np.abs(r.support_forces)
    fmag = np.sqrt((f**2).sum(axis=2))
    fpk, fw = r.support_force_peaks()
    rows = [[n, fmt.num(fpk[i], 1), fmt.num(fw[i] * 30 / np.pi, 0), fmt.num(fmag[-1, i], 1)] for i, n in enumerate(m.support_names)]
    out.append(_table(["support", "peak |F| [N] (refined)", "at [rpm]", "at top speed [N]"], rows, 1))
    out.append(f"<p>Validity: {_esc(str(r.linear_validity))}</p>")
    return "".join(out)


def _clearance_section(m, warnings) -> str:
    c = m.clearance(response_speeds(m))
    rows = []
    for j, name in enumerate(c.stop_names):
        i = int(np.argmin(c.margin[:, j]))
        fc = c.first_contact_speed[j]
        rows.append([name, fmt.num(c.clearance[j] * 1e3, 2), fmt.num(c.static_approach[j] * 1e3, 3),
                     fmt.num(c.margin[i, j] * 1e3, 3), fmt.num(c.speeds[i] * 30 / np.pi, 0),
                     "none" if fc is None else fmt.num(fc * 30 / np.pi, 0)])
    table = _table(["stop", "clearance [mm]", "static approach [mm]", "smallest margin [mm]", "at [rpm]",
                    "first contact [rpm]"], rows, 1)
    return (f"<p>Margin = clearance − the static displacement of the stop point towards the wall − the largest "
            f"excursion of its 1× orbit ({_esc(c.model)} response). Stops change nothing in a linear response; "
            f"a margin ≤ 0 means the tub would reach the wall there.</p>" + table + _img(c.plot(), "clearance margins"))


def _runup_section(m, warnings) -> str:
    from .transient import Profile

    if not m._info.get("profile"):
        return ('<div class="note">The file has no <code>[operation] profile</code>, so no run-up is simulated. '
                "Add one, e.g. <code>profile = [[0, 0], [20, 1200]]</code> (t in s, rpm), or run "
                "<code>tubdrum simulate FILE --ramp 20:1200</code>.</div>")
    profile = Profile.from_machine(m)
    tr = m.simulate(profile, profile.duration)
    warnings += tr.warnings
    p = next(iter(m.probes), [0.0, 0.0, 0.0])
    out = [f"<p>Run-up from rest along the file's profile ({_esc(tr.method)}, {profile.duration:g} s to "
           f"{fmt.num(profile.max_speed * 30 / np.pi, 0)} rpm), at {_esc(p)}: the envelope (half peak-to-peak per "
           f"revolution) against the instantaneous speed, over the steady-state response.</p>"]
    out.append(_img(tr.plot_envelope(p), "run-up envelope"))
    out.append(_img(tr.plot_orbit(p), "orbit"))
    env = tr.envelope(p)
    out.append(f"<p>Largest single-direction amplitude during the run-up {fmt.mm(env.peak)} ({_esc(env.peak_direction)}) at "
               f"{fmt.num(env.peak_speed * 30 / np.pi, 0)} rpm; largest excursion from rest {fmt.mm(np.max(env.excursion))} "
               f"({'exact large-motion model' if tr.model == 'nonlinear' else 'linear model'}).</p>")
    if tr.linear_validity is not None:
        out.append(f"<p>Validity: {_esc(str(tr.linear_validity))}</p>")
    if tr.model == "nonlinear":
        return "".join(out)
    try:
        trn = m.simulate(profile, profile.duration, t_eval=tr.t, model="nonlinear", rtol=1e-7)
    except TubdrumError as e:
        out.append(f"<p>The exact large-motion model was not run: {_esc(str(e))}.</p>")
    else:
        envn = trn.envelope(p)
        diff = float(np.max(np.abs(trn.vibration_at(p) - tr.vibration_at(p))))
        peak = float(np.max(np.abs(trn.vibration_at(p))))
        out.append(f"<p>The exact large-motion model (finite rotations, element geometry, gravity, the unbalance as a "
                   f"point mass, the drive reaction) along the same profile: largest single-direction amplitude "
                   f"{fmt.mm(envn.peak)} ({_esc(envn.peak_direction)}) at {fmt.num(envn.peak_speed * 30 / np.pi, 0)} rpm; "
                   f"the linear run differs from it by at most {fmt.mm(diff)} ({diff / peak:.1%} of its peak).</p>")
    return "".join(out)


def _balancer_section(m, warnings) -> str:
    from . import balancer
    from .transient import Profile

    devs = balancer.devices(m)
    profile = Profile.from_machine(m)
    eff = m.balancer_efficiency(profile)
    rows = [[str(i), d["kind"], ", ".join(f"R {r[0] * 1e3:g} mm, y {r[1] * 1e3:g} mm, {r[4]} x {r[2]:g} kg" for r in d["rings"])]
            for i, d in enumerate(devs)]
    out = [_table(["device", "kind", "rings"], rows),
           f"<p>Along the file's profile ({profile.duration:g} s to {fmt.num(profile.max_speed * 30 / np.pi, 0)} rpm, exact "
           f"large-motion model, the devices' balls or liquid segments as degrees of freedom), the amplitude at "
           f"{_esc(eff.probe)} without the devices over the amplitude with them (the paper's efficiency): "
           f"{fmt.num(eff.at_resonance, 3)} at resonance (largest envelope values), {fmt.num(eff.mean, 3)} over the run "
           f"(envelope means). The paper measured 1.65 on its initial rig and 1.79 after correcting its layout.</p>",
           _img(eff.plot(), "amplitude envelopes with and without the devices"),
           _img(balancer.plot_angles(eff.with_run, devs), "angles of the balls or liquid segments on the drum")]
    return "".join(out)


def _cabinet_section(m, warnings) -> str:
    from .plotting import new_figure, title

    d = m.to_dict()
    st = m.static_equilibrium()
    wk = m.walking()
    rows = []
    for j, (f, n) in enumerate(zip(d["foot"], m.foot_names)):
        k = int(np.argmin(wk.margin[:, j]))
        sl = wk.slip_speeds[j]
        rows.append([n, ", ".join(fmt.num(v * 1e3, 0) for v in f["point"]), ", ".join(f"{v:.3g}" for v in f["stiffness"]),
                     fmt.num(f["friction_coefficient"], 2), fmt.num(st.foot_forces[j, 2], 1),
                     f"{fmt.num(min(float(wk.margin[k, j]), float(wk.min_margin[j]) if wk.min_margin is not None else np.inf), 1)}"
                     f" near {fmt.num(wk.speeds_rpm[k], 0)} rpm",
                     "never" if not np.isfinite(sl) else f"{fmt.num(sl * 30 / np.pi, 0)} rpm"])
    cab = d["cabinet"]
    out = [f"<p>The cabinet ({fmt.num(cab['mass'], 1)} kg, centre "
           f"({', '.join(fmt.num(v * 1e3, 0) for v in cab['center'])}) mm) is a second rigid body on its feet: every "
           f"linear analysis above has 12 coordinates (the tub's six, absolute, then the cabinet's about its centre); "
           f"each element joins a tub point to a cabinet point. With gravity the tub is linearised about its "
           f"equilibrium relative to the cabinet as drawn, and the cabinet sags on its feet under the whole weight "
           f"(first order).</p>",
           _table(["foot", "point [mm]", "stiffness [N/m]", "μ", "static load [N]", "smallest margin [N]", "slides from"],
                  rows),
           f"<p><b>Verdict</b>: the machine {_esc(wk.verdict)}. A foot's margin is the smallest, over a revolution, of "
           f"μ·N − |F_t| with the static load included; the yaw margin is the floor's friction torque about the "
           f"vertical through the feet's centre minus the yaw moment (smallest {fmt.num(float(wk.yaw_margin.min()), 2)} N·m). "
           f"Model: {_esc(wk.model)}.</p>",
           _img(wk.plot(), "foot loads, floor force and walking margins against speed")]
    from . import cabinet

    w = wk.speeds[wk.speeds > 0]
    if w.size and cabinet.unbalance_amount(m) > 0:
        tr, _ = cabinet.floor_transmissibility(m, w)
        fig, ax = new_figure(1, 1)
        ax.semilogy(w * 30 / np.pi, tr, lw=1.5)
        ax.set_xlabel("drum speed [rpm]")
        ax.set_ylabel("floor transmissibility |ΣF_foot| / (U ω²)")
        title(fig, m.name, "Floor transmissibility")
        k = int(np.argmax(tr))
        out.append(f"<p>Floor transmissibility (the largest total floor force over a revolution over the unbalance "
                   f"force U·ω²): largest {fmt.num(float(tr[k]), 3)} at {fmt.num(w[k] * 30 / np.pi, 0)} rpm, "
                   f"{fmt.num(float(tr[-1]), 3)} at {fmt.num(w[-1] * 30 / np.pi, 0)} rpm.</p>")
        out.append(_img(fig, "floor transmissibility against speed"))
    out.append(_feet_runup(m))
    return "".join(out)


def _feet_runup(m) -> str:
    """A run-up on the feet in time (the feet as floor contacts): each foot's normal load and slide."""
    from . import cabinet
    from .plotting import new_figure, title
    from .transient import Profile

    try:
        prof = Profile.from_machine(m)
        t_end = prof.duration
    except errors.ArgumentError:
        prof, t_end = Profile.ramp(20.0, m.speed_range[1]), 20.0
    run = cabinet.simulate(m, prof, t_end)
    x = run.speed * 30 / np.pi
    fig, (ax1, ax2) = new_figure(2, 1, height=6.0, sharex=True)
    for j, n in enumerate(run.foot_names):
        ax1.plot(x, run.foot_forces[:, j, 2], lw=0.6, label=n)
        ax2.plot(x, np.hypot(run.slide[:, j, 0], run.slide[:, j, 1]) * 1e3, lw=1.0, label=n)
    ax1.axhline(0.0, color="k", lw=0.8)
    ax1.set_ylabel("normal load N [N]")
    ax1.legend(fontsize=8)
    ax2.set_ylabel("slide on the floor [mm]")
    ax2.set_xlabel("drum speed [rpm]")
    title(fig, m.name, f"Run-up on the feet in time, {t_end:g} s (feet as floor contacts)")
    ws = run.walk_speed
    verdict = (f"a foot first slips or lifts at {fmt.num(ws * 30 / np.pi, 1)} rpm" if ws is not None else
               "no foot slips or lifts")
    return (f"<p>Run-up along the file's profile ({t_end:g} s) with the feet as unilateral contacts with Coulomb "
            f"friction on the floor ({run.model}): {verdict}. Normal loads "
            f"{fmt.num(float(run.foot_forces[:, :, 2].min()), 1)}–{fmt.num(float(run.foot_forces[:, :, 2].max()), 1)} N. "
            "A run-up passes a lightly damped resonance before its amplitude builds, so it can stay on its feet where "
            "the steady margin above is negative: the steady margin is the conservative verdict.</p>"
            + _img(fig, "feet run-up: normal loads and slides"))


def _friction_section(m, warnings) -> str:
    from .friction import friction_study
    from .harmonic import compare

    w = response_speeds(m, 600)
    w = w[w > 0]
    hb = m.unbalance_response(w, model="harmonic-balance")
    warnings += hb.warnings
    probe = next(iter(m.probes), None) or [0.0, 0.0, 0.0]
    rows, resp, labels = [], [hb], ["harmonic balance (first harmonic, linearised)"]
    # the multi-harmonic balance of the large-motion model up to 2.5x the first-harmonic peak speed
    # (about 120 points: a few seconds), where the linearisation and the single harmonic matter
    peak_w = hb.path_speeds[int(np.argmax(np.abs(hb.at(next(iter(m.probes), None) or [0.0, 0.0, 0.0])).max(axis=1)))]
    wm = w[w <= 2.5 * peak_w]
    wm = wm[:: max(1, len(wm) // 120)]
    if wm.size >= 2:
        try:
            mh = m.unbalance_response(wm, model="harmonic-balance", harmonics=5)
            warnings += mh.warnings
            resp.append(mh)
            labels.append("multi-harmonic balance, large-motion model (5 harmonics)")
        except errors.TubdrumError as e:  # e.g. no large-motion data (element lengths)
            rows.append(["multi-harmonic balance, large-motion model", _esc(str(e)), "", ""])
    for state in ("slipping", "stuck"):
        try:
            resp.append(m.unbalance_response(w, model="linear", friction=state))
            labels.append(f"linear, friction {state}")
        except errors.TubdrumError as e:  # e.g. stuck with a rigid mount, or an undamped stuck resonance
            rows.append([f"linear, friction {state}", _esc(str(e)), "", ""])
    for r, lab in zip(resp, labels):
        amp = np.abs(r.at(probe))
        i, j = np.unravel_index(int(np.argmax(amp)), amp.shape)
        top = fmt.num(amp[-1].max() * 1e3, 3) if r.speeds[-1] >= w[-1] else "—"
        rows.insert(len(rows), [lab, fmt.num(amp[i, j] * 1e3, 3), "xyz"[j] + f" at {fmt.num(r.speeds[i] * 30 / np.pi, 0)}",
                                top])
    folds = ", ".join(fmt.num(v * 30 / np.pi, 1) for v in hb.folds)
    folds = f"folds at {folds} rpm" if folds else "no folds"
    out = [f"<p>Each friction damper is a Jenkins element (slider F_f in series with its mount k_m, the dashpot beside "
           f"it). The harmonic balance replaces it by its describing function on the damper's elongation amplitude and "
           f"follows the path in speed by pseudo-arc-length continuation ({len(hb.path_speeds)} points, "
           f"{folds}, {int(np.count_nonzero(~hb.stable))} points unstable by the slow flow of the first harmonic). The "
           f"multi-harmonic balance solves the large-motion model instead (exact geometry and rotations, each friction "
           f"loop's higher harmonics; first harmonics shown): what a long constant-speed run settles to. The "
           f"linear analyses take the sliders stuck (k_m in place of the slider) or slipping (slider absent): the two "
           f"bounds the friction damper moves between.</p>",
           _table([f"{probe}", "largest 0-peak [mm]", "direction, at [rpm]", "at top speed [mm]"], rows, 1)]
    d = "x"
    amp = np.abs(hb.at(probe))
    d = "xyz"[int(np.argmax(amp.max(axis=0)))]
    out.append(_img(compare(resp, labels, probe, direction=d, log=True,
                            title=f"Friction dampers: harmonic balance against the linear bounds ({d})"),
                    "harmonic balance against stuck and slipping"))
    st = friction_study(m, speeds=w)
    o = st.optimum
    trows = [[fmt.num(r["friction"], 2), fmt.num(r["resonance_mm"], 3), fmt.num(r["resonance_rpm"], 0),
              fmt.num(r["force_N"], 2), fmt.num(r["amplitude_ratio"], 3), fmt.num(r["force_ratio"], 3)] for r in st.table()]
    out.append(f"<p>Trade-off over the friction force of every friction damper alike (harmonic balance): the resonance "
               f"amplitude at {_esc(st.probe)} against the force the supports pass to the cabinet at "
               f"{fmt.num(st.top_speed * 30 / np.pi, 0)} rpm (0-peak, the semi-major axis of the total force's ellipse), "
               f"each normalised by {_esc(st.reference_name)} with its viscous dampers (linear: "
               f"{fmt.num(st.reference_amplitude * 1e3, 3)} mm, {fmt.num(st.reference_force, 2)} N). Brent's bounded "
               f"minimiser of the worse of the two ratios gives F_f = {fmt.num(o['friction'], 2)} N "
               f"({fmt.num(o['amplitude'] * 1e3, 3)} mm, {fmt.num(o['force'], 2)} N, worst ratio "
               f"{fmt.num(o['worst'], 3)}; {o['evaluations']} paths).</p>")
    out.append(_table(["F_f [N]", "resonance [mm]", "at [rpm]", "force at top speed [N]", "amplitude / ref",
                       "force / ref"], trows, 0))
    out.append(_img(st.plot(), "friction trade-off"))
    # production scatter: each friction damper's F_f drawn independently, uniform within ±20 %
    dists = {f"damper[{i}].friction": ("uniform", 0.8 * f[0], 1.2 * f[0])
             for i, f in enumerate(m.damper_friction) if f is not None}
    mc = m.monte_carlo(64, dists, w, output=probe, seed=0, model="harmonic-balance")
    worst = np.asarray(mc.values).max(axis=1)
    p5, p50, p95 = np.percentile(worst, [5, 50, 95])
    out.append(f"<p>Production scatter (64 machines, each friction damper's F_f drawn independently and uniformly "
               f"within ±20 % of the file's, harmonic balance, seed 0): the largest single-direction 0-peak amplitude "
               f"at {_esc(str(probe))} has median {fmt.num(p50 * 1e3, 3)} mm, 5–95 % range {fmt.num(p5 * 1e3, 3)}–"
               f"{fmt.num(p95 * 1e3, 3)} mm.</p>")
    return "".join(out)


def _audit_section(m, warnings) -> str:
    au = m.audit()
    warnings += au.warnings
    rows = []
    for r in au.rules:
        cls = "pass" if r.passed else "miss"
        rows.append(f'<tr><td class="l">{_esc(r.name)}</td><td class="{cls}">{"pass" if r.passed else "miss"}</td>'
                    f'<td>{_esc(_fmt_rule_value(r.value, r))}</td><td>{_esc(_fmt_rule_value(r.limit, r))}</td>'
                    f'<td class="l">{_esc(r.explanation)}</td></tr>')
    table = ('<table><tr><th class="l">requirement</th><th>verdict</th><th>value</th><th>limit</th>'
             '<th class="l">explanation</th></tr>' + "".join(rows) + "</table>")
    return table + _img(au.plot(), "audit drawing") + f"<pre>{_esc(au.summary())}</pre>"


def _fmt_rule_value(v, rule):
    unit = getattr(rule, "unit", None)
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not np.isfinite(x):
        return "n/a"
    if unit == "deg":
        return f"{fmt.num(x, 2)}°"
    if unit in ("m", None):
        return fmt.mm(x, 1)
    return f"{x:.4g} {unit}"


def write_report(m, outdir, *, force: bool = False, progress: bool = False, svg: bool = False) -> Path:
    """Writes ``outdir/report.html`` (self-contained) and returns its path.

    Refuses to overwrite an existing report unless ``force``. Raises :class:`tubdrum.TubdrumError`
    if any section failed (the page is still written, showing the failures).
    """
    out = Path(outdir)
    page = out / "report.html"
    if page.exists() and not force:
        raise errors.ArgumentError(f"output: {page} exists; pass force=True (--force) to overwrite it")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rep = _Report(m, progress)
    rep.section("Machine", lambda w: _machine_section(m, w))
    if m.has_static_load:
        rep.section("Static equilibrium under gravity", lambda w: _static_section(m, w))
    rep.section("System matrices", lambda w: _matrices_section(m, w))
    rep.section("Modes", lambda w: _modes_section(m, w))
    rep.section("Campbell diagram and critical speeds", lambda w: _campbell_section(m, w))
    rep.section("Unbalance response", lambda w: _response_section(m, w))
    if m.has_friction and not m.has_cabinet:  # the harmonic balance does not take the cabinet
        rep.section("Friction dampers", lambda w: _friction_section(m, w))
    if m.stop_names:
        rep.section("End stops and clearance", lambda w: _clearance_section(m, w))
    if m.has_cabinet:
        rep.section("Cabinet, feet and floor: walking", lambda w: _cabinet_section(m, w))
    else:  # a machine on its feet runs up in the cabinet section
        rep.section("Run-up through resonance", lambda w: _runup_section(m, w))
    rep.section("Layout audit (the paper's requirements)", lambda w: _audit_section(m, w))
    if m.to_dict().get("balancer"):
        rep.section("Self-balancing devices", lambda w: _balancer_section(m, w))
    if rep.bar is not None:
        rep.bar.close()
    import tubdrum

    stamp = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    head = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>tubdrum report: {_esc(m.name)}</title>"
            f"<style>{CSS}</style></head><body><h1>{_esc(m.name)}</h1>"
            f"<p class=\"sub\">tubdrum {tubdrum.__version__} report, {stamp}, computed in "
            f"{time.perf_counter() - t0:.1f} s. Units SI unless stated; speeds in rpm.</p>")
    warn = list(dict.fromkeys(rep.warnings))  # each once, in the order the sections raised them
    if warn:
        head += ('<div class="fail"><b>Warnings</b> (numbers below that should not be taken at face value):<ul>'
                 + "".join(f"<li>{_esc(w)}</li>" for w in warn) + "</ul></div>")
    page.write_text(head + "".join(rep.parts) + "</body></html>", encoding="utf-8")
    if rep.failures:
        raise errors.TubdrumError(f"report written to {page}, but sections failed: " + "; ".join(rep.failures))
    return page

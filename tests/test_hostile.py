"""A round of hostile inputs, by class of the defects a new user found (crashes on valid input,
unbounded reads, silent defaults, limits enforced in one path only, missing warnings, coarse-grid
peaks, provenance, inconsistent measures, cosmetics). Every case must end in a result that is
sane (finite or labelled, warned where a person would want a warning) or in a ScenarioError /
ArgumentError naming what the user wrote; never a crash, a hang, a traceback or silent nonsense.

``python tests/test_hostile.py`` prints the number of cases per class; ``test_case_count`` asserts
that there are at least 200.
"""

from __future__ import annotations

import copy
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

import tubdrum
from tubdrum import ArgumentError, ScenarioError
from tubdrum.cli import _check_summary

REF = tubdrum.reference_machine().to_dict()
TOP = tubdrum.rpm(1200.0)


def ref():
    return copy.deepcopy(REF)


def sane_text(text: str):
    """No NaN or inf shown as a number, no negative zero, no 20+ digit integers."""
    assert not re.search(r"\bnan\b", text, re.I), text
    assert not re.search(r"\binf\b", text, re.I), text
    assert not re.search(r"-0\.0+\b(?![1-9])", text), text
    assert not re.search(r"\d{20,}", text), text


# ----------------------------------------------------------------------------- valid but odd machines
def _mut(**kw):
    def f():
        d = ref()
        for k, v in kw.items():
            if v is None:
                d.pop(k, None)
            else:
                v(d)
        return d
    return f


def _set(path, value):
    def f(d):
        t = d
        keys = path.split(".")
        for k in keys[:-1]:
            t = t[int(k)] if isinstance(t, list) else t[k]
        t[keys[-1]] = value
    return f


def _all(kind, key, value):
    def f(d):
        for e in d.get(kind, []):
            if key in e or (key == "components" and "components" in e):
                e[key] = value
    return f


ODD = {
    "no-unbalance": _mut(unbalance=None),
    "no-probes": _mut(probe=None),
    "no-dampers": _mut(damper=None),
    "no-springs": _mut(spring=None),
    "no-supports": _mut(spring=None, damper=None),
    "no-operation": _mut(operation=None),
    "no-profile": _mut(operation=lambda d: d["operation"].pop("profile", None)),
    "empty-drum": _mut(unbalance=None, drum=lambda d: d.update(drum={"mass": 0.0})),
    "speed-range-from-300": _mut(operation=_set("operation.speed_rpm", [300.0, 1200.0])),
    "zero-damping": _mut(damper=lambda d: [e.update({k: (0.0 if k == "damping" else [0.0, 0.0, 0.0])})
                                           for e in d["damper"] for k in list(e) if k in ("damping", "components")]),
    "huge-unbalance": _mut(unbalance=_set("unbalance.0.amount", 50.0)),
    "stiff-springs": _mut(spring=_all("spring", "stiffness", 1e9)),
    "light-tub": _mut(tub=lambda d: d["tub"].update(mass=0.5, inertia=[0.01, 0.01, 0.01])),
    "offset-drum": _mut(drum=lambda d: d["drum"].update(axis=[0.05, -0.04], center=0.09)),
}

ANALYSES = ["check", "audit", "response", "simulate"]


def _analyse(m, what):
    if what == "check":
        s = _check_summary(m)
        import json

        json.dumps(s, allow_nan=False)  # the --json output must be valid JSON
        text = _cli_text("check", m)
        warnings = s["warnings"]
    elif what == "audit":
        au = m.audit()
        text = au.summary() + repr(au)
        import json

        json.dumps(au.to_json(), allow_nan=False)
        warnings = au.warnings
        amp = au.peak_amplitude_m
    elif what == "response":
        r = m.unbalance_response(np.linspace(1.0, m.speed_range[1], 301))
        pts = list(m.probes) or [[0.0, 0.0, 0.0]]
        pk = max(float(np.max(r.peak_amplitudes(p)[0])) for p in pts)
        text = repr(r)
        warnings = r.warnings
        amp = pk
    else:
        tr = m.simulate(tubdrum.Profile.ramp(5.0, m.speed_range[1]), 5.0)
        text = repr(tr)
        warnings = tr.warnings
        pts = list(m.probes.values()) or [np.zeros(3)]
        amp = max(float(np.max(np.abs(tr.q[:, :3] + np.cross(tr.q[:, 3:], p)))) for p in pts)
    sane_text(text)
    if what != "check":
        from tubdrum.diagnostics import LINEAR_FRACTION, characteristic_length

        L, _ = characteristic_length(m)
        if amp > LINEAR_FRACTION * L:
            assert any("linear range" in w for w in warnings), (what, amp, warnings)
    if m.undamped_modes().rigid_body.any():
        assert any("rigid-body" in w for w in warnings), (what, warnings)


def _cli_text(cmd, m):
    """stdout of ``tubdrum CMD FILE`` run in this process on the machine written to a file."""
    import contextlib
    import io
    import tempfile

    from tubdrum.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        f = os.path.join(tmp, "m.toml")
        with open(f, "w") as fh:
            fh.write(m.to_toml())
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            rc = main([cmd, f])
    assert rc == 0, buf.getvalue()
    return buf.getvalue()


CASES_A = [(name, what) for name in ODD for what in ANALYSES]


@pytest.mark.parametrize("name,what", CASES_A, ids=[f"{a}-{b}" for a, b in CASES_A])
def test_valid_odd_machines_give_sane_results(name, what):
    m = tubdrum.Machine.from_dict(ODD[name]())
    _analyse(m, what)


# ----------------------------------------------------------------------------- unbounded reads
def _fifo(tmp_path):
    p = tmp_path / "pipe.toml"
    os.mkfifo(p)
    return p


def _big_file(tmp_path):
    p = tmp_path / "big.toml"
    # a 50 MB array in a syntactically valid scenario: refused by size before it is parsed
    with open(p, "w") as f:
        f.write("[tub]\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[operation]\nprofile = [")
        f.write("[0.0, 0.0], " * (50_000_000 // 12))
        f.write("]\n")
    return p


def _symlink_zero(tmp_path):
    p = tmp_path / "zero.toml"
    p.symlink_to("/dev/zero")
    return p


READS = {
    "dev-zero": lambda tmp: "/dev/zero",
    "dev-urandom": lambda tmp: "/dev/urandom",
    "dev-null": lambda tmp: "/dev/null",
    "directory": lambda tmp: str(tmp),
    "fifo": lambda tmp: str(_fifo(tmp)),
    "symlink-to-dev-zero": lambda tmp: str(_symlink_zero(tmp)),
    "50-MB-file": lambda tmp: str(_big_file(tmp)),
    "missing": lambda tmp: str(tmp / "missing.toml"),
}


@pytest.mark.parametrize("case", sorted(READS))
def test_unbounded_reads_refused_by_load(tmp_path, case):
    with pytest.raises(ScenarioError) as ei:
        tubdrum.load(READS[case](tmp_path))
    assert "scenario" in str(ei.value) or "read" in str(ei.value)


@pytest.mark.parametrize("case", sorted(READS))
def test_unbounded_reads_refused_by_cli(tmp_path, case):
    p = subprocess.run([sys.executable, "-m", "tubdrum", "check", READS[case](tmp_path)], capture_output=True,
                       text=True, timeout=60, env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "Traceback" not in p.stderr and "error:" in p.stderr


DICT_SIZES = {
    "profile-numpy-50MB": lambda d: d["operation"].update(profile=np.zeros((3_125_000, 2))),
    "profile-list-1e5": lambda d: d["operation"].update(profile=[[0.0, 0.0]] * 100_000),
    "profile-65-knots": lambda d: d["operation"].update(profile=[[float(t), 600.0] for t in range(65)]),
    "inertia-1e6": lambda d: d["tub"].update(inertia=list(range(1_000_000))),
    "name-10MB": lambda d: d.update(name="x" * 10_000_000),
    "spring-list-10k": lambda d: d.update(spring=[{}] * 10_000),
    "dict-1e5-keys": lambda d: d.update(operation={f"k{i}": 0 for i in range(100_000)}),
}


@pytest.mark.parametrize("case", sorted(DICT_SIZES))
def test_oversized_dicts_refused(case):
    d = ref()
    DICT_SIZES[case](d)
    with pytest.raises(ScenarioError):
        tubdrum.Machine.from_dict(d)


# ----------------------------------------------------------------------------- silent defaults
DEFAULTS = {
    "drum-polar-missing": (lambda d: d["drum"]["inertia"].pop("polar"), "drum.inertia.polar"),
    "drum-transverse-missing": (lambda d: d["drum"]["inertia"].pop("transverse"), "drum.inertia.transverse"),
    "drum-inertia-missing": (lambda d: d["drum"].pop("inertia"), "drum.inertia."),
    "drum-inertia-empty": (lambda d: d["drum"].update(inertia={}), "drum.inertia."),
    "drum-mass-changed-from-zero": (lambda d: d.update(drum={"mass": 5.0}), "drum.inertia."),
}


@pytest.mark.parametrize("case", sorted(DEFAULTS))
def test_required_data_not_defaulted(case):
    mutate, path = DEFAULTS[case]
    d = ref()
    mutate(d)
    with pytest.raises(ScenarioError) as ei:
        tubdrum.Machine.from_dict(d)
    assert str(ei.value).startswith(path) and "required" in str(ei.value)


def test_empty_drum_may_omit_inertia():
    d = ref()
    d.pop("unbalance")
    d["drum"] = {"mass": 0.0}
    m = tubdrum.Machine.from_dict(d)
    # J_p = 0 here is the documented default of a massless drum: no gyroscopic term at any speed
    assert np.all(m.matrices(speed=100.0).G == 0.0)


# ----------------------------------------------------------------------------- one limit, every path
M = tubdrum.reference_machine()
BAD_SPEEDS = [1.0e5, 1.0e9, 1.0e300, math.inf, math.nan, -1.0]
PATHS = {
    "unbalance_response": (lambda w: M.unbalance_response([1.0, w]), "speeds"),
    "modes": (lambda w: M.modes(w), "speed"),
    "campbell": (lambda w: M.campbell([0.0, w]), "speeds"),
    "profile-constant": (lambda w: tubdrum.Profile.constant(w), "speed"),
    "simulate-number": (lambda w: M.simulate(w, 1.0), "speed"),
    "profile-ramp": (lambda w: tubdrum.Profile.ramp(10.0, w), "speed_end"),
    "profile-table": (lambda w: tubdrum.Profile.table([(0.0, 0.0), (1.0, w)]), "profile"),
    "audit-speeds": (lambda w: M.audit(speeds=[1.0, w]), "speeds"),
    "sweep-speeds": (lambda w: M.sweep({"drum.center": [0.0]}, [1.0, w]), "speeds"),
    "matrices-forcing": (lambda w: M.forcing(w) if not math.isfinite(w) or w < 0 else M.unbalance_response([w]), "speed"),
    "forcing": (lambda w: M.forcing(w), "speed"),
    "matrices": (lambda w: M.matrices(speed=w), "speed"),
    "file-speed_rpm": (lambda w: M.with_changes({"operation.speed_rpm": [0.0, w * 30 / math.pi]}), "operation.speed_rpm"),
    "file-profile": (lambda w: M.with_changes({"operation.profile": [[0.0, 0.0], [10.0, w * 30 / math.pi]]}),
                     "operation.profile[1]"),
}
CASES_D = [(p, w) for p in PATHS for w in BAD_SPEEDS]


@pytest.mark.parametrize("path,w", CASES_D, ids=[f"{p}-{w:g}" for p, w in CASES_D])
def test_speed_limit_on_every_path_names_the_field(path, w):
    call, name = PATHS[path]
    with pytest.raises((ArgumentError, ScenarioError)) as ei:
        call(w)
    msg = str(ei.value)
    assert msg.startswith(name), (path, msg)
    sane_text_ignoring_value(msg)


def sane_text_ignoring_value(msg):
    """Error messages may quote the bad value (nan, inf); they must never print a 20+ digit number."""
    assert not re.search(r"\d{20,}", msg), msg


CLI_SPEEDS = [
    (["frf", "reference", "--speeds", "0:1e9:11"], "--speeds"),
    (["frf", "reference", "--speeds", "0:1e300:11"], "--speeds"),
    (["frf", "reference", "--speeds", "0:inf:11"], "--speeds"),
    (["campbell", "reference", "--speeds", "0:2000:11", "--hz"], "--speeds"),
    (["modes", "reference", "--speed", "1e7"], "--speed"),
    (["modes", "reference", "--speed", "nan"], "--speed"),
    (["simulate", "reference", "--ramp", "10:1e6"], "--ramp"),
    (["simulate", "reference", "--t-end", "0"], "--t-end"),
    (["simulate", "reference", "--t-end", "-5"], "--t-end"),
    (["campbell", "reference", "--harmonics", "one"], "--harmonics"),
    (["frf", "reference", "--point", "1e300,0,0"], "--point"),
    (["simulate", "reference", "--point", "nan,0,0"], "--point"),
    (["montecarlo", "reference", "--samples", "1000000000", "--vary", "unbalance[0].amount=uniform(0,0.3)"], "samples"),
]


@pytest.mark.parametrize("argv,name", CLI_SPEEDS, ids=[" ".join(a[:1] + a[2:]) for a, _ in CLI_SPEEDS])
def test_cli_limits_name_the_option(argv, name):
    p = subprocess.run([sys.executable, "-m", "tubdrum", *argv], capture_output=True, text=True, timeout=120,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert name in p.stderr and "Traceback" not in p.stderr, p.stderr
    assert not re.search(r"\d{20,}", p.stderr), p.stderr


# ----------------------------------------------------------------------------- warnings
def _no_dampers():
    d = ref()
    d.pop("damper")
    return tubdrum.Machine.from_dict(d)


def _no_springs():
    d = ref()
    d.pop("spring")
    return tubdrum.Machine.from_dict(d)


WARN = {
    # 0.05 s: 1/(0.05 s) = 20 steps per second; the 1200 rpm revolution (20 Hz) gets 1 step
    "newmark-step-0.05": (lambda: M.simulate(tubdrum.Profile.ramp(20.0, TOP), 20.0, method="newmark", step=0.05), "under-resolved"),
    "alpha-step-0.01": (lambda: M.simulate(tubdrum.Profile.ramp(5.0, TOP), 5.0, method="generalized-alpha", step=0.01), "under-resolved"),
    # 2.3 Hz is the highest mode at rest: 1/(2.3·20) = 0.0217 s passes at 0 rpm, 0.03 s does not
    "newmark-step-slow-spin": (lambda: M.simulate(tubdrum.Profile.constant(1.0), 3.0, method="newmark", step=0.03), "under-resolved"),
    "no-dampers-response": (lambda: _no_dampers().unbalance_response(np.linspace(1, TOP, 300)), "low damping"),
    "no-dampers-audit": (lambda: _no_dampers().audit(), "low damping"),
    "no-dampers-runup": (lambda: _no_dampers().simulate(tubdrum.Profile.ramp(5.0, TOP), 5.0), "low damping"),
    "no-springs-response": (lambda: _no_springs().unbalance_response(np.linspace(1, TOP, 300)), "rigid-body"),
    "no-springs-runup": (lambda: _no_springs().simulate(tubdrum.Profile.ramp(5.0, TOP), 5.0), "rigid-body"),
    "no-springs-audit": (lambda: _no_springs().audit(), "rigid-body"),
    "huge-unbalance": (lambda: M.unbalance_response(np.linspace(1, TOP, 300), [{"amount": 5.0}]), "linear range"),
}


@pytest.mark.parametrize("case", sorted(WARN))
def test_warnings_where_a_person_wants_one(case):
    make, word = WARN[case]
    res = make()
    assert any(word in w for w in res.warnings), res.warnings


def test_undamped_unsprung_machine_audits_with_unbounded_or_huge_peaks():
    """Every spring and damper set to 0: the peak search lands on undamped resonances (a singular
    system). The audit completes, its text reads "unbounded" or a number with a warning, never a
    failure or "inf"/"nan"."""
    d = ref()
    for kind, keys in (("spring", ("stiffness", "lateral_stiffness")), ("damper", ("damping", "lateral_damping"))):
        for e in d[kind]:
            for k in keys:
                if k in e:
                    e[k] = 0.0
            if "components" in e:
                e["components"] = [0.0, 0.0, 0.0]
    au = tubdrum.Machine.from_dict(d).audit()
    sane_text(au.summary())
    import json

    json.dumps(au.to_json(), allow_nan=False)
    assert any("rigid-body" in w for w in au.warnings)


def test_reference_machine_has_no_warnings():
    """The control: the shipped machine's response, run-up and audit carry no warning (its 15 mm
    peak is 8 % of its 185 mm drum radius, under the 10 % rule; its modes have ζ ≥ 0.04)."""
    assert M.unbalance_response(np.linspace(1, TOP, 300)).warnings == []
    assert M.simulate(tubdrum.Profile.from_machine(M), 20.0).warnings == []
    assert M.audit().warnings == []


# ----------------------------------------------------------------------------- coarse grids
GRIDS = [3, 5, 7, 11, 21, 51]


@pytest.mark.parametrize("n", GRIDS)
def test_coarse_grid_peaks_are_refined(n):
    fine = M.unbalance_response(np.linspace(0.0, TOP, 20001))
    # the fine grid's step is 125.66/20000 = 6.3e-3 rad/s; at ζ ≈ 0.05 the resonance's half-power
    # width 2ζω ≈ 1.3 rad/s, so the fine grid resolves the peak to better than 1e-4 relative
    truth = np.abs(fine.at("front edge top")).max(axis=0)
    coarse = M.unbalance_response(np.linspace(0.0, TOP, n))
    got, _ = coarse.peak_amplitudes("front edge top")
    # a grid of n >= 3 speeds over 0-1200 rpm straddles the 119-147 rpm resonances with at least one
    # local maximum only when a grid speed falls near them; where none does (n = 3) the largest
    # grid value is the top speed and the refinement has nothing to polish: the peak is then at
    # least the grid's maximum, never less
    grid_max = np.abs(coarse.at("front edge top")).max(axis=0)
    assert np.all(got >= grid_max * (1 - 1e-12))
    if n >= 5:
        np.testing.assert_allclose(got[0], truth[0], rtol=2e-3)


# ----------------------------------------------------------------------------- cosmetics: huge values
NUMERIC_FIELDS = ["tub.mass", "drum.mass", "drum.center", "drum.radius", "drum.inertia.polar", "drum.inertia.transverse",
                  "spring[0].stiffness", "spring[1].lateral_stiffness", "damper[0].damping", "unbalance[0].amount",
                  "unbalance[0].axial", "unbalance[0].phase_deg", "spring[0].angle_deg", "spring[0].rotation_deg"]
HUGE = [1e300, -1e300, 1e25]
CASES_I = [(f, v) for f in NUMERIC_FIELDS for v in HUGE]


@pytest.mark.parametrize("field,value", CASES_I, ids=[f"{f}={v:g}" for f, v in CASES_I])
def test_huge_values_refused_without_301_digit_numbers(field, value):
    try:
        m = M.with_changes({field: value})
    except ScenarioError as e:
        assert str(e).startswith(field.split(".")[0].split("[")[0]), str(e)
        sane_text_ignoring_value(str(e))
        return
    # accepted: the outputs must still read well
    sane_text(repr(m) + _cli_text("check", m))


def test_reprs_are_short():
    cb = M.campbell(np.linspace(0, TOP, 101))
    assert len(repr(cb)) < 1000
    for r in (M.modes(TOP), M.undamped_modes(), M.unbalance_response(np.linspace(1, TOP, 101)),
              M.simulate(tubdrum.Profile.from_machine(M), 20.0), M.connectivity()):
        assert len(repr(r)) < 1000, type(r).__name__


# ----------------------------------------------------------------------------- provenance
PROVENANCE = {
    "renamed": lambda d: d.update(name="my machine"),
    "other-unbalance": lambda d: d["unbalance"][0].update(amount=0.3),
    "mass-radius-unbalance": lambda d: d["unbalance"][0].pop("amount") and None or d["unbalance"][0].update(mass=1.0, radius=0.1),
    "no-unbalance": lambda d: d.pop("unbalance"),
    "heavier-tub": lambda d: d["tub"].update(mass=80.0),
}


@pytest.mark.parametrize("case", sorted(PROVENANCE))
def test_paper_geometry_text_claims_only_what_it_ran_on(case):
    from tubdrum.paper import _geometry_text, paper_machine

    d = ref()
    PROVENANCE[case](d)
    base = tubdrum.Machine.from_dict(d)
    text = _geometry_text(paper_machine(base), base, "/somewhere/my.toml")
    assert "reference.toml" not in text and "12.5 kg x 14.8 mm" not in text and "(assumed)" not in text
    assert "Source: /somewhere/my.toml" in text
    # the resolved unbalance: amount, or mass x radius (1.0 kg x 0.1 m = 100 g m)
    expect = {"other-unbalance": "U = 300 g m", "mass-radius-unbalance": "U = 100 g m", "no-unbalance": "unbalance: none"}
    if case in expect:
        assert expect[case] in text, text


def test_paper_geometry_text_of_the_reference_keeps_its_sources():
    from tubdrum.paper import _geometry_text, paper_machine

    text = _geometry_text(paper_machine(M), M, "ignored")
    assert "reference.toml" in text and "(assumed)" in text


# ----------------------------------------------------------------------------- measures named apart
def test_demo_and_audit_name_different_measures_differently():
    from tubdrum.report import demo_summary

    s = demo_summary(M)
    au = M.audit()
    assert "largest single-direction 0-peak amplitude" in s["text"] and "orbit semi-major axis" in s["text"]
    assert "orbit semi-major axis" in au.summary() and "orbit semi-major axis" in au.to_json()["peak_amplitude_measure"]
    # the same probe, two measures: the orbit's semi-major axis is the larger (max over the ellipse
    # of |Re(v e^{iωt})| >= max_j |v_j|), and each figure is labelled with its own name
    assert s["peak_orbit_semi_major_axis_mm"] >= s["peak_amplitude_mm"]
    assert s["peak_orbit_semi_major_axis_mm"] == pytest.approx(au.peak_amplitude_m * 1e3)


# ----------------------------------------------------------------------------- the count
CLASSES = {
    "1 crashes on valid input": len(CASES_A),
    "2 unbounded reads (load, CLI, dicts)": 2 * len(READS) + len(DICT_SIZES),
    "3 silent defaults": len(DEFAULTS) + 1,
    "4 limits on every path (API, file, CLI)": len(CASES_D) + len(CLI_SPEEDS),
    "5 warnings": len(WARN) + 2,
    "6 coarse-grid peaks": len(GRIDS),
    "7 provenance": len(PROVENANCE) + 1,
    "8 measures named apart": 1,
    "9 cosmetics (huge values, reprs)": len(CASES_I) + 1,
}


def test_case_count():
    assert sum(CLASSES.values()) >= 200, CLASSES


if __name__ == "__main__":
    for k, v in CLASSES.items():
        print(f"{v:5d}  {k}")
    print(f"{sum(CLASSES.values()):5d}  total")

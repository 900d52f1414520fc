"""Design audit: constructed machines with known answers, couplings removed by each
rule, costs recomputed from the corrected machines, bad arguments.

The constructed machines are point-symmetric (every element has a twin at −r with the same
tensor), so their stiffness and damping axes pass through O by construction; mirror symmetry in
all three planes makes A and D diagonal. Each breaker changes one thing by a known amount, which
is then the value the rule must report.
"""

import copy
import math

import numpy as np
import pytest

import tubdrum
from tubdrum import _core
from tubdrum.errors import ArgumentError

RULES = ["1", "2", "3", "4a", "4b", "5a", "5b"]

def fine_peak(native, point, speeds, n=2001):
    """Independent peak: a fine grid between the neighbours of every local maximum of the coarse curve."""
    amp, _ = _core.response_curves(native, list(point), speeds)
    best = 0.0
    for i in range(len(amp)):
        if (i == 0 or amp[i] >= amp[i - 1]) and (i + 1 == len(amp) or amp[i] >= amp[i + 1]):
            fine = np.linspace(speeds[max(i - 1, 0)], speeds[min(i + 1, len(speeds) - 1)], n)
            best = max(best, float(np.max(_core.response_curves(native, list(point), fine)[0])))
    return best



def rot(axis, deg):
    t = math.radians(deg)
    c, s = math.cos(t), math.sin(t)
    if axis == "y":
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def symmetric_dict():
    """8 vertical springs at (±a, ±b, ±c), 4 vertical dampers at (±a', ±b', 0)."""
    springs, dampers = [], []
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                p = np.array([0.2 * sx, 0.15 * sy, 0.25 * sz])
                springs.append({"attach": p.tolist(), "anchor": (p + [0, 0, 0.4 * sz]).tolist(),
                                "stiffness": 5000.0, "lateral_stiffness": 800.0})
            p = np.array([0.18 * sx, 0.12 * sy, 0.0])
            dampers.append({"attach": p.tolist(), "anchor": (p + [0, 0, -0.3]).tolist(),
                            "damping": 150.0, "lateral_damping": 30.0})
    return {
        "name": "symmetric test layout",
        "tub": {"mass": 50.0, "inertia": [1.5, 2.0, 1.2]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.2, "polar": 0.3}, "axis": [0.0, 0.0], "center": 0.0,
                 "radius": 0.2, "length": 0.2},
        "unbalance": [{"amount": 0.1}],
        "spring": springs,
        "damper": dampers,
        "probe": [{"name": "front edge top", "point": [0.0, 0.2, 0.3]}],
        "operation": {"speed_rpm": [0.0, 1000.0]},
    }


def transform(d, kind, *, shift=None, turn=None, about_origin=False):
    """Shifts the elements of `kind`, or turns their directions (about their attachment, or with
    their positions about O when about_origin)."""
    d = copy.deepcopy(d)
    for e in d[kind]:
        a, n = np.array(e["attach"]), np.array(e["anchor"]) - np.array(e["attach"])
        if shift is not None:
            a = a + shift
        if turn is not None:
            n = turn @ n
            if about_origin:
                a = turn @ a
        e["attach"], e["anchor"] = a.tolist(), (a + n).tolist()
    return d


def breaker(rid):
    d = symmetric_dict()
    if rid == "1":
        d["drum"]["axis"] = [0.02, 0.0]
        return d, 0.02
    if rid == "2":
        R = rot("z", 5.0)
        d["tub"]["inertia"] = (R @ np.diag([1.5, 2.0, 1.2]) @ R.T).tolist()
        d = transform(d, "spring", turn=R, about_origin=True)
        return transform(d, "damper", turn=R, about_origin=True), 5.0
    if rid == "3":
        d["drum"]["center"] = 0.05
        return d, 0.05
    if rid == "4a":
        return transform(d, "spring", shift=np.array([0.0, 0.03, 0.0])), 0.03
    if rid == "4b":
        return transform(d, "spring", turn=rot("y", 10.0)), 10.0
    if rid == "5a":
        return transform(d, "damper", shift=np.array([0.0, 0.04, 0.0])), 0.04
    if rid == "5b":
        return transform(d, "damper", turn=rot("y", 10.0)), 10.0
    raise KeyError(rid)


def offdiag(a):
    return np.max(np.abs(a - np.diag(np.diag(a)))) / np.max(np.abs(a))


def test_symmetric_layout_passes_everything_with_diagonal_matrices():
    m = tubdrum.Machine.from_dict(symmetric_dict())
    au = m.audit()
    assert [r.id for r in au.rules] == RULES
    assert all(r.passed for r in au.rules), au.summary()
    assert au.l_c < 1e-12
    assert np.allclose(au.stiffness_center, 0.0, atol=1e-12)
    assert np.allclose(au.damping_center, 0.0, atol=1e-12)
    assert au.stiffness.is_main_center and au.damping.is_main_center
    mats = m.matrices()
    assert offdiag(mats.A) < 1e-12 and offdiag(mats.D) < 1e-12
    for r in au.rules:
        assert r.terms == ()


@pytest.mark.parametrize("rid", RULES)
def test_each_breaker_fails_its_rule_alone(rid):
    d, expected = breaker(rid)
    au = tubdrum.Machine.from_dict(d).audit()
    failed = [r.id for r in au.rules if not r.passed]
    assert failed == [rid], au.summary()
    r = au.rule(rid)
    assert r.value == pytest.approx(expected, rel=1e-9)
    assert r.terms, "a miss must name the matrix or forcing terms it produces"
    assert r.cost is not None and r.correction


def test_stiffness_axes_meet_at_a_chosen_point():
    """Pairs of single-direction springs placed symmetrically about c: each pair's resultant
    passes through c, so the three axes meet there."""
    c = np.array([0.013, -0.021, 0.034])
    springs = []
    for axis, offset_axis, k in ((0, 1, 3000.0), (1, 2, 1500.0), (2, 0, 7000.0)):
        comp = [0.0, 0.0, 0.0]
        comp[axis] = k
        for s in (-1, 1):
            p = c.copy()
            p[offset_axis] += s * 0.2
            springs.append({"attach": p.tolist(), "components": comp})
    d = symmetric_dict()
    d["spring"] = springs
    au = tubdrum.Machine.from_dict(d).audit()
    assert np.max(np.abs(au.stiffness_center - c)) < 1e-9
    assert au.stiffness.is_main_center
    assert np.all(au.stiffness.pairwise_distances < 1e-9)
    assert au.l_c == pytest.approx(np.linalg.norm(c), rel=1e-9)
    assert not au.rule("4a").passed


def bad_dict():
    """Every rule broken at once."""
    d = symmetric_dict()
    d["drum"]["axis"] = [0.02, 0.01]
    d["drum"]["center"] = 0.04
    d["tub"]["inertia"] = [[1.5, 0.05, 0.02], [0.05, 2.0, -0.04], [0.02, -0.04, 1.2]]
    d = transform(d, "spring", shift=np.array([0.01, 0.03, 0.05]))
    d = transform(d, "spring", turn=rot("y", 8.0))
    d = transform(d, "damper", shift=np.array([-0.02, 0.04, 0.03]))
    return transform(d, "damper", turn=rot("z", 6.0) @ rot("y", 7.0))


TINY = 1e-12


def test_each_correction_removes_exactly_its_couplings():
    m = tubdrum.Machine.from_dict(bad_dict())
    au = m.audit()
    assert all(not r.passed for r in au.rules), au.summary()
    mats = m.matrices()
    M0, A0, D0 = mats.M, mats.A, mats.D
    m2 = 10.0
    xd, yd, zd = 0.02, 0.04, 0.01

    def c(rid):
        return au.corrected_matrices(rid)

    # rule 1: the static moments of the drum's mass from x_D, z_D (and their products) go, y_D's stay
    M1 = c("1")["M"]
    for i, j in ((4, 0), (3, 1), (4, 2), (5, 1)):
        assert abs(M0[i, j]) > 1e-3 and abs(M1[i, j]) < TINY
    assert M1[3, 2] == pytest.approx(m2 * yd) and M1[5, 0] == pytest.approx(-m2 * yd)
    assert np.array_equal(c("1")["A"], A0) and np.array_equal(c("1")["D"], D0)
    # rule 2: the products of inertia tying Y to X and Z go; the drum's own parts remain
    M2 = c("2")["M"]
    assert M2[3, 4] == pytest.approx(-m2 * xd * yd, abs=TINY)
    assert M2[4, 5] == pytest.approx(-m2 * yd * zd, abs=TINY)
    assert M2[3, 5] == pytest.approx(M0[3, 5])
    # rule 3: y_D's static moments go, and the unbalance no longer forces the tilts α, γ
    M3 = c("3")["M"]
    assert abs(M3[3, 2]) < TINY and abs(M3[5, 0]) < TINY
    assert M3[4, 0] == pytest.approx(M0[4, 0])
    F3 = au.rule("3").corrected_machine.forcing(50.0)
    F0 = m.forcing(50.0)
    assert abs(F0[3]) > 1e-3 and abs(F0[5]) > 1e-3
    assert abs(F3[3]) < TINY and abs(F3[5]) < TINY  # Q_α = y·f_z, Q_γ = −y·f_x with y = 0
    # rules 4a/5a: all static moments of stiffness/damping go; the translational block is unchanged
    for rid, key, before in (("4a", "A", A0), ("5a", "D", D0)):
        X = c(rid)[key]
        assert np.max(np.abs(before[0:3, 3:6])) > 1.0
        assert np.max(np.abs(X[0:3, 3:6])) < 1e-9 * np.max(np.abs(X))
        assert np.allclose(X[0:3, 0:3], before[0:3, 0:3], rtol=1e-13, atol=0)
        assert np.array_equal(c(rid)["M"], M0)
    # rules 4b/5b: the translational products (a12, a13, a23) go; M untouched
    for rid, key, before in (("4b", "A", A0), ("5b", "D", D0)):
        X = c(rid)[key]
        # the corrected block is diagonal in the tub's principal inertia axes
        E = au.tub_principal_axes
        T = E.T @ X[0:3, 0:3] @ E
        assert offdiag(E.T @ before[0:3, 0:3] @ E) > 1e-3
        assert offdiag(T) < 1e-9
        assert np.array_equal(c(rid)["M"], M0)
        assert np.trace(X[0:3, 0:3]) == pytest.approx(np.trace(before[0:3, 0:3]))


def test_costs_are_recomputed_from_the_corrected_machines(ref):
    au = ref.audit()
    speeds = au.speeds
    for r in au.rules:
        assert r.cost is not None
        if r.corrected_machine is None:
            continue
        amp, force = _core.response_curves(r.corrected_machine._native, au.probe_point.tolist(), speeds)
        # the reported peak is the grid maximum refined between grid points
        assert np.max(amp) <= r.cost.peak_amplitude_corrected_m * (1 + 1e-12)
        # fine grids around every local maximum find the same peak
        peak = fine_peak(r.corrected_machine._native, au.probe_point.tolist(), speeds)
        assert peak == pytest.approx(r.cost.peak_amplitude_corrected_m, rel=1e-4)
        assert np.max(force) <= r.cost.peak_force_corrected_n * (1 + 1e-12)
    amp0, _ = _core.response_curves(ref._native, au.probe_point.tolist(), speeds)
    assert np.max(amp0) <= au.peak_amplitude_m * (1 + 1e-12)


def test_reference_audit(ref):
    au = ref.audit()
    # the reference file puts the axis, the drum and the inertia right, and its springs above O
    for rid in ("1", "2", "3"):
        assert au.rule(rid).passed
    r4 = au.rule("4a")
    assert not r4.passed and au.stiffness_center[2] > 0
    assert int(np.argmax(np.abs(au.stiffness_center))) == 2
    assert r4.value == pytest.approx(au.l_c)
    text = au.summary()
    for rid in RULES:
        assert f"] {rid}:" in text
    js = au.to_json()
    assert js["stiffness_center_mm"][2] == pytest.approx(au.stiffness_center[2] * 1e3)
    assert js["rules"][3]["value_mm"] == pytest.approx(r4.value * 1e3)
    assert "limit_deg" in js["rules"][1]
    import json

    json.dumps(js)


def test_limits_are_configurable(ref):
    au = ref.audit(stiffness_center_m=1.0, damping_center_m=1.0)
    assert au.passed
    assert au.rule("4a").limit == 1.0
    assert ref.audit(limits={"axis_offset_m": 0.0}).rule("1").limit == 0.0


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"stiffness_center_m": -0.01}, "stiffness_center_m"),
        ({"principal_axis_deg": float("nan")}, "principal_axis_deg"),
        ({"limits": {"stiffnes_center_m": 0.01}}, "stiffness_center_m"),
        ({"meet_tol_m": -1.0}, "meet_tol_m"),
        ({"speeds": [10.0, 5.0]}, "speeds"),
        ({"probe": "nowhere"}, "nowhere"),
    ],
)
def test_bad_arguments(ref, kwargs, word):
    with pytest.raises(ArgumentError, match=word):
        ref.audit(**kwargs)


def test_plot_three_views(ref, tmp_path):
    fig = ref.audit().plot()
    assert len(fig.axes) == 3
    from tubdrum.plotting import save

    assert save(fig, tmp_path / "audit").exists()

"""Friction dampers (Jenkins elements) in time: the scenario fields and their errors, the return
mapping, and time runs against independent one-DOF integrators and Den Hartog's solution.
"""

import re

import numpy as np
import pytest

import tubdrum


def friction_machine(friction=40.0, mount=2.0e4, damping=None, base=None):
    d = (base or tubdrum.reference_machine()).to_dict()
    for dm in d["damper"][:2]:
        dm["friction"] = friction
        if mount is not None:
            dm["mount_stiffness"] = mount
        if damping is None:
            dm.pop("damping", None)
        else:
            dm["damping"] = damping
    return tubdrum.Machine.from_dict(d)


def test_friction_fields_round_trip():
    m = friction_machine()
    assert m.has_friction and not tubdrum.reference_machine().has_friction
    assert m.damper_friction == [(40.0, 2.0e4), (40.0, 2.0e4), None]
    assert tubdrum.Machine.from_toml(m.to_toml()).to_dict() == m.to_dict()
    m2 = m.with_changes({"damper[*].friction": 55.0, "damper[0].mount_stiffness": 3.0e4})
    # damper[*] skips the bellows given by components (a slider needs an axis)
    assert m2.damper_friction == [(55.0, 3.0e4), (55.0, 2.0e4), None]
    assert friction_machine(mount=None).damper_friction[0] == (40.0, None)


def test_default_linear_assembly_takes_the_slider_slipping():
    """Slipping: the slider is absent, the dashpot stays; no dashpot and no slider: D loses it."""
    ref = tubdrum.reference_machine()
    same = friction_machine(damping=175.0)
    np.testing.assert_array_equal(same.matrices(20.0).D, ref.matrices(20.0).D)
    np.testing.assert_array_equal(same.matrices(20.0).A, ref.matrices(20.0).A)
    bare = friction_machine()
    d = ref.to_dict()
    for dm in d["damper"][:2]:
        dm["damping"] = 0.0
    np.testing.assert_array_equal(bare.matrices(20.0).D, tubdrum.Machine.from_dict(d).matrices(20.0).D)


@pytest.mark.parametrize(
    "change, path, words",
    [
        ({"friction": -1.0}, r"damper\[0\]\.friction", ">= 0"),
        ({"friction": float("nan")}, r"damper\[0\]\.friction", "finite"),
        ({"friction": 10.0, "mount_stiffness": 0.0}, r"damper\[0\]\.mount_stiffness", "> 0"),
        ({"friction": 10.0, "mount_stiffness": -5.0}, r"damper\[0\]\.mount_stiffness", "> 0"),
        ({"mount_stiffness": 5.0e3}, r"damper\[0\]\.mount_stiffness", "only on a friction damper"),
        ({"friction": 10.0, "length": None}, r"damper\[0\]\.length", "l0"),
        ({"friction": 10.0, "projection": "paper"}, r"damper\[0\]\.projection", "tensor"),
        ({"friction": 10.0, "damping": -3.0}, r"damper\[0\]\.damping", ">= 0"),
    ],
)
def test_bad_friction_damper_names_the_field(change, path, words):
    d = tubdrum.reference_machine().to_dict()
    for k, v in change.items():
        if v is None:
            d["damper"][0].pop(k)
        else:
            d["damper"][0][k] = v
    with pytest.raises(tubdrum.ScenarioError, match=path) as e:
        tubdrum.Machine.from_dict(d)
    assert words in str(e.value)


def test_friction_on_components_is_refused():
    d = tubdrum.reference_machine().to_dict()
    d["damper"][2]["friction"] = 5.0
    with pytest.raises(tubdrum.ScenarioError, match=r"damper\[2\]\.components") as e:
        tubdrum.Machine.from_dict(d)
    assert "axis" in str(e.value)
    d = tubdrum.reference_machine().to_dict()
    d["spring"][0]["friction"] = 5.0
    with pytest.raises(tubdrum.ScenarioError, match=r"spring\[0\]"):
        tubdrum.Machine.from_dict(d)


# ---------------------------------------------------------------- one-DOF oscillators in time
#
# A machine built as two one-DOF oscillators: six springs given by `components` at (±L, 0, 0),
# (0, ±L, 0), (0, 0, ±L), each diag(k_s, k_s, k_s) (translation stiffness 6 k_s along every axis,
# no coupling to the rotations by symmetry), one friction damper along x and one along z, both at O
# with their world ends 1 km away (Δℓ = x and z to 1e-9 at these amplitudes), the drum's centre at O,
# one unbalance U at O, no gravity. The exact model then gives m ẍ + k x + f_x = U ω² cos ωt and
# m z̈ + k z + f_z = −U ω² sin ωt with m = m₁ + m₂ (the unbalance's reaction, as a point mass of the
# drum), each an independent one-DOF Jenkins oscillator.

M1, M2, KS, L = 50.0, 10.0, 4000.0, 1.0
MASS, K = M1 + M2, 6 * KS
WN = np.sqrt(K / MASS)


def oscillators(friction, mount, unbalance, damping=0.0):
    springs = [{"attach": list(p), "components": [KS, KS, KS]}
               for p in ((L, 0, 0), (-L, 0, 0), (0, L, 0), (0, -L, 0), (0, 0, L), (0, 0, -L))]
    dampers = []
    for anchor in ([-1000.0, 0.0, 0.0], [0.0, 0.0, -1000.0]):
        d = {"attach": [0.0, 0.0, 0.0], "anchor": anchor, "friction": friction, "damping": damping}
        if mount is not None:
            d["mount_stiffness"] = mount
        dampers.append(d)
    return tubdrum.Machine.from_dict({
        "name": "two one-DOF Jenkins oscillators",
        "tub": {"mass": M1, "inertia": [2.0, 2.0, 2.0]},
        "drum": {"mass": M2, "inertia": {"transverse": 0.1, "polar": 0.2}},
        "unbalance": [{"amount": unbalance}],
        "spring": springs,
        "damper": dampers,
        "probe": [{"name": "O", "point": [0.0, 0.0, 0.0]}],
    })


def jenkins_1dof(m, k, c, F0, w, Ff, km, t_end, phase=0.0):
    """An independent one-DOF Jenkins oscillator m x'' + c x' + k x + f = F0 cos(w t + phase) from
    rest, f the chain's force: the smooth phases integrated by scipy's RK45 (rtol 1e-10) with the
    switches located as events: stick (f = km (x - s), s fixed) until |f| = Ff; slip (f = +-Ff,
    s following) until x' = 0. km None: a rigid mount (stick: x' = 0 until |F - k x| > Ff)."""
    from scipy.integrate import solve_ivp

    t, y, s, mode = 0.0, np.array([0.0, 0.0]), 0.0, 0
    ts, xs = [], []
    force = lambda t: F0 * np.cos(w * t + phase)  # noqa: E731
    while t < t_end:
        if mode == 0 and km is None:
            x0 = y[0]
            rhs = lambda t, y: [0.0, 0.0]  # noqa: E731
            ev = lambda t, y, x0=x0: abs(force(t) - k * x0) - Ff  # noqa: E731
            if abs(force(t) - k * x0) > Ff:
                mode = int(np.sign(force(t) - k * x0))
                continue
        elif mode == 0:
            rhs = lambda t, y, s=s: [y[1], (force(t) - c * y[1] - k * y[0] - km * (y[0] - s)) / m]  # noqa: E731
            ev = lambda t, y, s=s: abs(km * (y[0] - s)) - Ff  # noqa: E731
        else:
            rhs = lambda t, y, g=mode: [y[1], (force(t) - c * y[1] - k * y[0] - g * Ff) / m]  # noqa: E731
            ev = lambda t, y, g=mode: y[1] * g  # noqa: E731
        ev.terminal = True
        ev.direction = 1 if mode == 0 else -1
        sol = solve_ivp(rhs, (t, t_end), y, events=ev, rtol=1e-10, atol=1e-13, max_step=2 * np.pi / w / 50)
        ts.append(sol.t)
        xs.append(sol.y[0])
        t, y = sol.t[-1], sol.y[:, -1].copy()
        if sol.status == 1:
            if mode == 0:
                mode = int(np.sign(force(t) - k * y[0])) if km is None else int(np.sign(y[0] - s))
            else:
                y[1] = 0.0
                if km is not None:
                    s = y[0] - mode * Ff / km
                mode = 0
                t += 1e-12
    return np.concatenate(ts), np.concatenate(xs)


def den_hartog(F0, k, m, Ff, w):
    """Den Hartog's exact steady amplitude of m x'' + k x + Ff sgn(x') = F0 cos(w t) in continuous
    motion (two stops per cycle): J. P. Den Hartog, "Forced vibrations with combined Coulomb and
    viscous friction", Trans. ASME 53 (APM-53-9), 107-115 (1931):
    X = (F0/k) sqrt(V^2 - (Ff/F0)^2 U^2), V = 1/(1 - b^2), U = sin(pi/b) / (b (1 + cos(pi/b))),
    b = w/wn. (Checked in the writing of this test against jenkins_1dof with a rigid mount: the
    formula and that integrator agree to 6e-11.)"""
    b = w / np.sqrt(k / m)
    V = 1.0 / (1.0 - b * b)
    U = np.sin(np.pi / b) / (b * (1.0 + np.cos(np.pi / b)))
    return F0 / k * np.sqrt(V * V - (Ff / F0) ** 2 * U * U)


def steady_amplitude(t, x, t_from):
    sel = t >= t_from
    return 0.5 * (np.max(x[sel]) - np.min(x[sel]))


@pytest.mark.parametrize("method", ["auto", "generalized-alpha"])
@pytest.mark.parametrize("beta, mount, damping", [(0.6, 5.0e4, 0.0), (1.4, 2.0e4, 30.0)])
def test_two_oscillators_match_an_independent_jenkins_integrator(beta, mount, damping, method):
    """Both integrators of the sliders: "auto" (dopri5 with the stick/slip switches as events on
    the dense output) and generalized-alpha (return mapping at every step)."""
    w = beta * WN
    F0, Ff = 100.0, 30.0
    m = oscillators(Ff, mount, F0 / w**2, damping)
    period = 2 * np.pi / w
    t_end = 60 * period
    r = m.simulate(tubdrum.Profile.constant(w), t_end, t_eval=np.linspace(0.0, t_end, 24001), method=method)
    assert r.model == "nonlinear" and r.method == ("dopri5" if method == "auto" else method)
    u = r.at("O")
    x_ref = jenkins_1dof(MASS, K, damping, F0, w, Ff, mount, t_end)
    z_ref = jenkins_1dof(MASS, K, damping, F0, w, Ff, mount, t_end, phase=np.pi / 2)
    for j, (t_ref, ref) in ((0, x_ref), (2, z_ref)):
        a = steady_amplitude(r.t, u[:, j], t_end - 10 * period)
        a_ref = steady_amplitude(t_ref, ref, t_end - 10 * period)
        # measured (the maximum over the samples, 400 per period, is itself good to 3e-5):
        # dopri5 3.3e-5 and 7e-7, generalized-alpha 4e-5 and 1.8e-5 (beta 0.6, 1.4)
        assert abs(a / a_ref - 1) < 2e-4, (j, a, a_ref)
    # the dampers' axial forces: without a dashpot the chain's, |f| <= F_f, reached while slipping
    if damping == 0.0:
        assert np.max(np.abs(r.damper_forces)) <= Ff * (1 + 1e-9)
        assert np.max(np.abs(r.damper_forces)) >= 0.999 * Ff
        # in the steady state the forcing's work per cycle is what the Masing loop of the elongation
        # amplitude X dissipates, 4 F_f (X - F_f/k_m), and so is the damper force's (measured: 4e-5)
        sel = r.t >= t_end - 10 * period
        x, v = u[:, 0], r.velocity_at("O")[:, 0]
        big_x = steady_amplitude(r.t, x, t_end - 10 * period)
        loop = 4 * Ff * (big_x - Ff / mount)
        w_force = np.trapezoid(F0 * np.cos(w * r.t[sel]) * v[sel], r.t[sel]) / 10
        w_damper = np.trapezoid(r.damper_forces[sel, 0] * v[sel], r.t[sel]) / 10
        assert w_force == pytest.approx(loop, rel=1e-3)
        assert w_damper == pytest.approx(loop, rel=1e-3)


@pytest.mark.parametrize("method", ["auto", "generalized-alpha"])
def test_rigid_mount_matches_den_hartog(method):
    """k_m -> infinity: a rigidly mounted slider (taken as k_m = F_f / 0.1 um) against Den Hartog's
    exact continuous-motion amplitude; measured: dopri5 -0.12 %, +0.41 %, generalized-alpha at its
    default step -0.13 %, +0.47 % (beta 0.6, 1.5; the stiff mount's bounce at each reversal costs
    amplitude as sqrt(F_f/k_m): an independent integrator with k_m = 3e8 N/m gives +0.4 %)."""
    F0, Ff = 100.0, 30.0
    for beta in (0.6, 1.5):
        w = beta * WN
        m = oscillators(Ff, None, F0 / w**2)
        period = 2 * np.pi / w
        t_end = 60 * period
        r = m.simulate(tubdrum.Profile.constant(w), t_end, t_eval=np.linspace(0.0, t_end, 24001), method=method)
        u = r.at("O")
        x_dh = den_hartog(F0, K, MASS, Ff, w)
        for j in (0, 2):
            a = steady_amplitude(r.t, u[:, j], t_end - 10 * period)
            assert abs(a / x_dh - 1) < 0.01, (beta, j, a, x_dh)


def test_linear_run_names_how_it_took_the_sliders():
    """A linear run of a friction machine takes the sliders slipping (the dashpot alone) or, on a
    machine taken stuck, adds the mount's force k_m*dl; its damper forces are those laws along the
    drawn axis n (from the tub point towards the world end: n = -(cos 70, 0, sin 70) for the
    reference's lower dampers, whose world end lies away from O)."""
    m = friction_machine(friction=20.0, mount=2.0e4, damping=50.0)
    p = tubdrum.Profile.constant(30.0)
    a = m.to_dict()["damper"][0]["attach"]
    chi = np.radians(70.0)
    n = -np.array([np.cos(chi), 0.0, np.sin(chi)])
    r = m.simulate(p, 1.0, model="linear")
    assert r.model == "linear (friction slipping)"
    np.testing.assert_allclose(r.damper_forces[:, 0], -50.0 * r.velocity_at(a) @ n, rtol=1e-12, atol=1e-12)
    assert np.all(np.isnan(r.damper_forces[:, 2]))  # the bellows by components has no axis
    st = m.with_friction_state("stuck").simulate(p, 1.0, model="linear")
    assert st.model == "linear (friction stuck)"
    expected = -50.0 * st.velocity_at(a) @ n - 2.0e4 * st.at(a) @ n
    np.testing.assert_allclose(st.damper_forces[:, 0], expected, rtol=1e-10, atol=1e-10)
    assert m.simulate(p, 0.2).model == "nonlinear"


def test_the_two_slider_integrators_agree_on_a_run_up():
    """The reference machine with friction dampers (F_f 40 N, k_m 2e4 N/m, h 50 N s/m) run up to
    600 rpm in 6 s: dopri5 with the switches as events and generalized-alpha with the return
    mapping are independent methods; measured: poses 9.3e-8 m apart, damper forces 9e-4 N (of 51.6 N)."""
    m = friction_machine(friction=40.0, mount=2.0e4, damping=50.0)
    p = tubdrum.Profile.ramp(6.0, tubdrum.rpm(600))
    te = np.linspace(0.0, 6.0, 6001)
    a = m.simulate(p, 6.0, t_eval=te, rtol=1e-10)
    b = m.simulate(p, 6.0, t_eval=te, method="generalized-alpha", step=1e-4)
    assert (a.method, b.method) == ("dopri5", "generalized-alpha")
    assert np.max(np.abs(a.pose - b.pose)) < 1e-6
    np.testing.assert_allclose(a.damper_forces[:, :2], b.damper_forces[:, :2], atol=1e-2)
    assert np.max(np.abs(a.damper_forces[:, :2])) > 40.0  # they slip (friction plus the dashpot)


@pytest.mark.parametrize(
    "edit, path, words",
    [
        (lambda d: d["damper"][0].update(friction="much"), r"damper\[0\]\.friction", "number"),
        (lambda d: d["damper"][0].update(frictoin=3.0), r"damper\[0\]\.frictoin", "did you mean `friction`"),
        (lambda d: d.update(stop=3), r"stop", "list of tables"),
        (lambda d: d.update(stop={"attach": [0, 0, 0]}), r"stop", r"\[\[stop\]\]"),
        (lambda d: d.update(stop=[{"attach": [0, 0, 0], "clearance": 0.01, "direction": ["a", "b", "c"],
                                   "stiffness": 1e5}]), r"stop\[0\]\.direction\[0\]", "number"),
    ],
)
def test_hostile_friction_and_stop_input_names_the_field(edit, path, words):
    d = tubdrum.reference_machine().to_dict()
    edit(d)
    with pytest.raises(tubdrum.ScenarioError, match=path) as e:
        tubdrum.Machine.from_dict(d)
    assert re.search(words, str(e.value))


def test_with_changes_on_a_viscous_damper_refuses_a_mount_alone():
    with pytest.raises(tubdrum.ScenarioError, match=r"damper\[0\]\.mount_stiffness.*friction"):
        tubdrum.reference_machine().with_changes({"damper[*].mount_stiffness": 1.0e4})


@pytest.mark.parametrize("mount", [None, 2.0e4])
def test_zero_friction_is_the_viscous_damper_bit_for_bit(mount):
    """F_f = 0: the chain carries no force on any branch, so both integrators give the reference
    machine's viscous run exactly (dopri5 with events, and generalized-alpha at a given step)."""
    ref = tubdrum.reference_machine()
    m = friction_machine(friction=0.0, mount=mount, damping=175.0)
    p = tubdrum.Profile.ramp(2.0, 60.0)
    np.testing.assert_array_equal(m.simulate(p, 2.0).pose, ref.simulate(p, 2.0, model="nonlinear").pose)
    a = m.simulate(p, 2.0, method="generalized-alpha", step=2e-3)
    b = ref.simulate(p, 2.0, model="nonlinear", method="generalized-alpha", step=2e-3)
    # the Newton scale counts the mount's force at 0.1 mm: the same states to the Newton tolerance
    np.testing.assert_allclose(a.pose, b.pose, rtol=0, atol=1e-14)

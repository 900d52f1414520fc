"""Harmonic balance with friction dampers, the stuck/slipping linear analyses and the friction
design studies.

Every expected value is computed in the test from something independent of the Rust solver: the
hysteresis loop integrated numerically, the one-DOF amplitude equation of the describing function
solved by a scalar root finder, Den Hartog's exact solution, the machine's own matrices plus the
mount stiffness written from the geometry, long nonlinear time runs.
"""

import numpy as np
import pytest
from scipy.optimize import brentq, fminbound

import tubdrum
from tubdrum import _core
from tubdrum.friction import brent_minimize, brent_root, friction_study

# ---------------------------------------------------------------- the describing function


def loop_force(ff, km, x, tau):
    """The steady Masing loop under Δℓ = X cos τ, from its branches: descending from (X, f_top) on
    [0, π], ascending from (−X, −f_top) on [π, 2π], each stuck (slope k_m) until it reaches ∓F_f."""
    d = x * np.cos(tau)
    if km is None:
        return np.where(np.sin(tau) < 0.0, ff, -ff)
    top = min(km * x, ff)
    t = np.mod(tau, 2 * np.pi)
    down = np.maximum(top - km * (x - d), -ff)
    up = np.minimum(-top + km * (d + x), ff)
    return np.where(t <= np.pi, down, up)


def first_harmonic(ff, km, x, n=400_000):
    tau = (np.arange(n) + 0.5) * 2 * np.pi / n
    f = loop_force(ff, km, x, tau)
    a1 = 2.0 * np.mean(f * np.cos(tau))
    b1 = 2.0 * np.mean(f * np.sin(tau))
    return a1 / x, -b1 / x  # f ≈ a1 cos τ + b1 sin τ = Re((k_eq + i k_q) X e^{iτ})


@pytest.mark.parametrize("km", [4.0e4, None])
def test_describing_function_is_the_first_harmonic_of_the_loop(km):
    ff = 30.0
    xs = ff / km if km else 1e-4
    xs_list = xs * np.array([0.5, 1.0, 1.2, 2.0, 7.0, 50.0])
    ke, kq = _core.describing_function(ff, km, xs_list)
    for x, a, b in zip(xs_list, ke, kq):
        ra, rb = first_harmonic(ff, km, x)
        scale = km if km else 4 * ff / (np.pi * x)
        assert abs(a - ra) < 1e-6 * scale and abs(b - rb) < 1e-6 * scale, (x, a, ra, b, rb)
    if km is None:  # pure Coulomb: equivalent damping 4 F_f/(π ω X), no stiffness
        np.testing.assert_allclose(kq, 4 * ff / (np.pi * xs_list), rtol=1e-14)
        np.testing.assert_array_equal(ke, 0.0)


# ---------------------------------------------------------------- two one-DOF oscillators
#
# Six springs by `components` at (±L, 0, 0), (0, ±L, 0), (0, 0, ±L), each diag(k_s, k_s, k_s):
# translation stiffness 6 k_s along every axis, no coupling to the rotations by symmetry; the drum's
# centre and the unbalance at O, no gravity, so x and z are two independent one-DOF oscillators of
# mass m₁ + m₂ forced by U ω² (1, 0, i). One friction damper along x and one along z, both at O.

M1, M2, KS, L = 50.0, 10.0, 4000.0, 1.0
MASS, K = M1 + M2, 6 * KS


def oscillators(friction=(20.0, 35.0), mount=(3.0e4, 5.0e4), damping=(0.0, 15.0), unbalance=0.05):
    springs = [{"attach": list(p), "components": [KS, KS, KS]}
               for p in ((L, 0, 0), (-L, 0, 0), (0, L, 0), (0, -L, 0), (0, 0, L), (0, 0, -L))]
    dampers = []
    for anchor, f, km, h in zip(([-1000.0, 0.0, 0.0], [0.0, 0.0, -1000.0]), friction, mount, damping):
        d = {"attach": [0.0, 0.0, 0.0], "anchor": anchor, "friction": f, "damping": h}
        if km is not None:
            d["mount_stiffness"] = km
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


def df_closed_form(ff, km, x):
    """k_eq + i k_q of the Masing loop (the textbook closed form, written here again)."""
    if km is None:
        return 4j * ff / (np.pi * x)
    xs = ff / km
    if x <= xs:
        return km + 0j
    beta = np.arccos(1.0 - 2.0 * xs / x)
    return km / np.pi * (beta - 0.5 * np.sin(2 * beta)) + 1j * 4 * ff * (x - xs) / (np.pi * x * x)


def one_dof_amplitude(w, f0, ff, km, h):
    """|X| solving |X|·|K − m ω² + iωh + K_f(|X|)| = |F₀| (bracketed root; the curve is single-valued
    for these parameters, checked by counting sign changes)."""
    g = lambda a: a * abs(K - MASS * w * w + 1j * w * h + df_closed_form(ff, km, a)) - abs(f0)
    grid = np.geomspace(1e-9, 1.0, 4000)
    s = np.sign([g(a) for a in grid])
    assert np.count_nonzero(np.diff(s)) == 1
    i = int(np.nonzero(np.diff(s))[0][0])
    a = brentq(g, grid[i], grid[i + 1], xtol=1e-16, rtol=1e-14)
    return f0 / (K - MASS * w * w + 1j * w * h + df_closed_form(ff, km, a))


def test_two_oscillators_equal_the_one_dof_describing_function_solution():
    m = oscillators()
    wn = np.sqrt(K / MASS)
    speeds = np.linspace(0.3 * wn, 3.0 * wn, 60)
    r = m.unbalance_response(speeds)  # auto: harmonic balance (the machine has friction dampers)
    assert r.model == "harmonic-balance" and len(r.folds) == 0
    np.testing.assert_array_equal(r.path_speeds, speeds)
    U = 0.05  # U ω_n² = 20 N < 4 F_f/π = 25.5 N: the slipping x damper bounds the resonance
    for k, w in enumerate(speeds):
        x_ref = one_dof_amplitude(w, U * w * w, 20.0, 3.0e4, 0.0)
        z_ref = one_dof_amplitude(w, 1j * U * w * w, 35.0, 5.0e4, 15.0)
        assert abs(r.q[k, 0] - x_ref) <= 1e-6 * abs(x_ref), (w, r.q[k, 0], x_ref)
        assert abs(r.q[k, 2] - z_ref) <= 1e-6 * abs(z_ref), (w, r.q[k, 2], z_ref)
    assert np.max(np.abs(r.q[:, [1, 3, 4, 5]])) < 1e-12 * np.max(np.abs(r.q))
    # the grid crosses the stick limit on both oscillators: stuck at the ends, slipping around resonance
    xs = np.array([20.0 / 3.0e4, 35.0 / 5.0e4])
    assert np.any(r.elongations < xs) and np.any(r.elongations > 3 * xs)
    assert r.stable.all()
    # support forces: a friction damper transmits its chain's first harmonic plus its dashpot's
    k = 20
    f_z = r.support_forces[k, 6 + 1]
    chain = df_closed_form(35.0, 5.0e4, abs(r.q[k, 2])) * r.q[k, 2] + 1j * speeds[k] * 15.0 * r.q[k, 2]
    assert abs(f_z[2] - chain) <= 1e-9 * abs(chain)


def den_hartog(F0, Ff, w):
    """Den Hartog (1931), exact continuous-motion amplitude of m x'' + k x + F_f sgn(x') = F₀ cos ωt."""
    b = w / np.sqrt(K / MASS)
    V = 1.0 / (1.0 - b * b)
    Uf = np.sin(np.pi / b) / (b * (1.0 + np.cos(np.pi / b)))
    return F0 / K * np.sqrt(V * V - (Ff / F0) ** 2 * Uf * Uf)


def test_rigid_mount_against_den_hartog():
    """k_m → ∞ (no mount_stiffness): the describing function's amplitude against Den Hartog's exact
    one at F_f/F₀ = 0.3 (the unbalance chosen per speed ratio b = ω/ω_n so). The harmonic balance
    equals the equivalent-damping formula X = (F₀/k)·√(1 − (4F_f/πF₀)²)/|1 − b²| to 1e-9; its
    distance from Den Hartog, measured: −7.6 %, −2.2 %, +1.6 %, +3.5 % at b = 0.5, 0.8, 1.25, 2 (the
    first harmonic is closest near resonance, where the motion is nearly harmonic)."""
    ff, ratio = 6.0, 0.3
    wn = np.sqrt(K / MASS)
    devs = []
    for b in DH_RATIOS:
        w = b * wn
        F0 = ff / ratio
        m = oscillators(friction=(ff, ff), mount=(None, None), damping=(0.0, 0.0), unbalance=F0 / w**2)
        r = m.unbalance_response(np.array([w]))
        x = abs(r.q[0, 0])
        formula = F0 / K * np.sqrt(1 - (4 * ff / (np.pi * F0)) ** 2) / abs(1 - b * b)
        assert abs(x / formula - 1) < 1e-9
        devs.append(x / den_hartog(F0, ff, w) - 1)
    np.testing.assert_allclose(devs, DH_DEVIATION, atol=2e-3)


DH_RATIOS = np.array([0.5, 0.8, 1.25, 2.0])
DH_DEVIATION = np.array([-0.0758, -0.0224, 0.0160, 0.0349])


# ---------------------------------------------------------------- the friction machine


def first_harmonic_amplitude(t, y, w):
    A = np.column_stack([np.ones_like(t)] + [f(j * w * t) for j in (1, 2, 3) for f in (np.cos, np.sin)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return np.hypot(c[1], c[2])


def test_continuation_through_resonance_has_no_gaps():
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 1200.0, 3000))
    r = m.unbalance_response(w, model="harmonic-balance")
    np.testing.assert_array_equal(r.path_speeds, w)  # no folds: every requested speed, in order
    assert r.stable.all() and r.folds.size == 0
    assert r.model == "harmonic-balance" and "harmonic-balance" in repr(r)
    # the steepest step between neighbours is a steep slope, not a jump: on a 20 times finer grid
    # between those two speeds the largest step shrinks in proportion (a jump would stay)
    a = np.abs(r.at("front edge top")).max(axis=1)
    i = int(np.argmax(np.abs(np.diff(a))))
    fine = np.concatenate([w[:i], np.linspace(w[i], w[i + 1], 21)])
    b = np.abs(m.unbalance_response(fine, model="harmonic-balance").at("front edge top")).max(axis=1)
    np.testing.assert_allclose(b[i], a[i], rtol=1e-9)
    np.testing.assert_allclose(b[-1], a[i + 1], rtol=1e-7)
    assert np.max(np.abs(np.diff(b[i:]))) < 0.15 * abs(a[i + 1] - a[i])


def test_friction_machine_peak_matches_the_reference_viscous_peak():
    """The file's F_f was chosen so: the harmonic-balance front-edge peak equals the reference
    machine's linear viscous peak (15.272 mm) to the grid's resolution."""
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 1200.0, 4000))
    ref = tubdrum.reference_machine().unbalance_response(w).peak_amplitudes("front edge top")[0].max()
    hb = np.abs(m.unbalance_response(w).at("front edge top")).max()
    assert abs(hb / ref - 1) < 1e-4, (hb, ref)
    # friction stays active at 1200 rpm: the dampers slip there (elongation above F_f/k_m)
    r = m.unbalance_response(w)
    assert np.all(r.elongations[-1] > 2 * 56.276 / 5.0e4)


def long_constant_speed_run(m, rpm):
    """A 40 s run of the large-motion model from rest at constant speed, its last 10 revolutions
    sampled 2000 times: (the run, the front edge's displacement (k, 3), ω)."""
    w = tubdrum.rpm(rpm)
    t_end, n_per = 40.0, 10
    tr = m.simulate(tubdrum.Profile.constant(w), t_end, model="nonlinear",
                    t_eval=np.linspace(t_end - n_per * 2 * np.pi / w, t_end, 2000))
    return tr, tr.at("front edge top"), w


@pytest.mark.parametrize("rpm, tol", [(60.0, 0.02), (300.0, 0.02), (88.8, 0.13)])
def test_harmonic_balance_against_long_nonlinear_time_runs(rpm, tol):
    """The first harmonic of a 40 s constant-speed nonlinear run (its last 10 revolutions) against
    the harmonic balance at the front edge, below (60 rpm), at (88.8 rpm, the HB peak) and above
    (300 rpm) resonance. Measured (largest direction): 1.7 % at 60 rpm, 1.4 % at 300 rpm; at the
    peak 11.5 % in x. There the front edge moves 15 mm on 0.2 m elements (the large-motion
    geometry alone gives 5 %: with ten times longer elements 2 % at 90 rpm) and one damper is at
    the stick-slip limit, where the first harmonic misses the loop's 3rd harmonic (4.5 % of the
    first in the time run): the single-harmonic method's limit, stated here rather than hidden. The
    multi-harmonic balance of the large-motion model closes it (the next test: 0.03 % at the peak)."""
    m = tubdrum.shipped_machine("friction")
    tr, a, w = long_constant_speed_run(m, rpm)
    grid = tubdrum.rpm(np.linspace(30.0, rpm, 300))
    hb = np.abs(m.unbalance_response(grid, model="harmonic-balance").at("front edge top")[-1])
    j = int(np.argmax(hb))
    err = first_harmonic_amplitude(tr.t, a[:, j], w) / hb[j] - 1
    assert abs(err) < tol, err


@pytest.mark.parametrize("rpm, start", [(60.0, 30.0), (88.8, 30.0), (300.0, 150.0)])
def test_multi_harmonic_balance_against_long_nonlinear_time_runs(rpm, start):
    """The multi-harmonic balance of the large-motion model (7 harmonics) against the first harmonic
    of a 40 s constant-speed run of the same model, at the front edge, below, at and above
    resonance: within 2 % in every direction. Measured: 300 rpm 1e-4; 88.8 rpm (the peak, where the
    first-harmonic balance of the linearised structure is 11.5 % off) 0.03 %; 60 rpm 1.1 %, where
    the stuck dampers leave the run's start-up transient undamped (its revolutions still differ by
    30 %), so the run, not the balance, limits the figure."""
    m = tubdrum.shipped_machine("friction")
    tr, a, w = long_constant_speed_run(m, rpm)
    r = m.unbalance_response(tubdrum.rpm(np.linspace(start, rpm, 40)), model="harmonic-balance", harmonics=7)
    assert r.harmonics == 7 and "large-motion" in r.structure and "large-motion" in repr(r)
    hb = np.abs(r.at("front edge top")[-1])
    for j in range(3):
        err = hb[j] / first_harmonic_amplitude(tr.t, a[:, j], w) - 1
        assert abs(err) < 0.02, (j, err)
    assert np.all(r.residuals < 1e-8)


def test_multi_harmonic_outputs_are_consistent():
    """q is the first harmonic of q_harmonics; .at is point_harmonics' first harmonic; with a small
    motion the exact point kinematics reduce to T(r)·X (to first order in the motion); the support
    forces' sum balances the first harmonic of the tub's inertia and unbalance (checked loosely: the
    total's size against the first-harmonic balance's)."""
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(300.0, 600.0, 5))
    r = m.unbalance_response(w, model="harmonic-balance", harmonics=3)
    assert r.q_harmonics.shape == (5, 4, 6)
    np.testing.assert_array_equal(r.q, r.q_harmonics[:, 1, :])
    ph = r.point_harmonics("front edge top")
    np.testing.assert_array_equal(r.at("front edge top"), ph[:, 1, :])
    lin = m.linear_point_motion(r.q, "front edge top")
    assert np.max(np.abs(ph[:, 1, :] - lin)) < 0.05 * np.max(np.abs(lin))
    hb1 = m.unbalance_response(w, model="harmonic-balance")
    np.testing.assert_allclose(np.abs(r.total_force), np.abs(hb1.total_force), rtol=0.1, atol=1.0)
    # clearance from it says what it measured
    c = m.clearance(response=r)
    assert "large-motion model, 3 harmonics" in c.model and "whole periodic orbit" in c.model
    assert m.clearance(response=hb1).model == "harmonic-balance"


def _static_offset(m, a):
    """p(q_s, a) − a by the Cardan convention R = Rx(α)·Ry(β)·Rz(γ), in NumPy (independent of
    the core's kinematics)."""
    q = np.asarray(m.static_equilibrium().q, float)
    (ca, sa), (cb, sb), (cg, sg) = [(np.cos(t), np.sin(t)) for t in q[3:]]
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    a = np.asarray(a, float)
    return q[:3] + rx @ ry @ rz @ a - a


def test_multi_harmonic_clearance_measures_the_whole_orbit():
    """The margins of a multi-harmonic response take the largest approach over the revolution of
    s + u(θ), u(θ) = u₀ + Σ Re(u_h·e^{ihθ}) (the static offset, the mean offset and every
    harmonic), against an independent dense sampling of the same orbit in NumPy (8192 phases):
    radial and along a direction, to 1e-9 m. (Measured on this case: at 88.7 rpm the side stop's
    excursion is 15.53 mm over the whole orbit against 16.28 mm from its first harmonic alone: the
    mean offset and the higher harmonics move it by 5 %, either way.)"""
    d = tubdrum.shipped_machine("friction").to_dict()
    d["stop"] = [
        {"name": "ring", "attach": [0.0, 0.175, 0.3], "clearance": 0.025, "direction": "radial", "stiffness": 2e5},
        {"name": "side", "attach": [0.2, 0.0, -0.1], "clearance": 0.02, "direction": [0.6, 0.0, 0.8],
         "stiffness": 2e5},
    ]
    m = tubdrum.Machine.from_dict(d)
    w = tubdrum.rpm(np.array([70.0, 85.0, 88.7, 120.0]))
    r = m.unbalance_response(w, model="harmonic-balance", harmonics=5)
    c = m.clearance(response=r)
    assert "whole periodic orbit" in c.model
    th = np.linspace(0.0, 2 * np.pi, 8192, endpoint=False)
    e = np.exp(1j * np.outer(np.arange(1, r.harmonics + 1), th))  # (H, phases)
    for j, stop in enumerate(m.stops):
        ph = r.point_harmonics(stop["attach"])  # (k, H + 1, 3)
        s = _static_offset(m, stop["attach"])
        x = s[None, :, None] + ph[:, 0, :].real[:, :, None] + np.einsum("khr,hp->krp", ph[:, 1:, :], e).real
        if stop["direction"] is None:
            approach = np.max(np.hypot(x[:, 0], x[:, 2]), axis=1)
        else:
            n = np.asarray(stop["direction"], float)
            n = n / np.linalg.norm(n)
            approach = np.max(np.einsum("r,krp->kp", n, x), axis=1)
        np.testing.assert_allclose(c.margin[:, j], c.clearance[j] - approach, rtol=0, atol=1e-9)


@pytest.mark.parametrize("kw, field", [
    ({"harmonics": 0}, "harmonics"), ({"harmonics": 16}, "harmonics"), ({"harmonics": 2.5}, "harmonics"),
    ({"harmonics": True}, "harmonics"), ({"harmonics": "3"}, "harmonics"), ({"harmonics": -1}, "harmonics"),
    ({"harmonics": 2 ** 40}, "harmonics"), ({"harmonics": None}, "harmonics"),
    ({"harmonics": 3, "samples": 5}, "samples"), ({"harmonics": 3, "samples": 3.0}, "samples"),
    ({"harmonics": 1, "samples": 64}, "samples"), ({"harmonics": 3, "samples": 10 ** 6}, "samples"),
])
def test_multi_harmonic_bad_arguments(kw, field):
    m = tubdrum.shipped_machine("friction")
    with pytest.raises(tubdrum.ArgumentError, match=field):
        m.unbalance_response(tubdrum.rpm(np.linspace(300.0, 400.0, 3)), model="harmonic-balance", **kw)


def test_multi_harmonic_needs_the_harmonic_balance():
    m = tubdrum.shipped_machine("friction")
    with pytest.raises(tubdrum.ArgumentError, match="harmonics.*harmonic-balance"):
        m.unbalance_response(tubdrum.rpm(np.array([300.0])), model="linear", harmonics=3)


# ---------------------------------------------------------------- linear analyses: stuck / slipping


def test_stuck_adds_the_mount_along_each_damper_axis():
    m = tubdrum.shipped_machine("friction")
    slip, stuck = m.matrices(friction="slipping"), m.matrices(friction="stuck")
    assert slip.friction == "slipping" and stuck.friction == "stuck"
    d = m.to_dict()
    add = np.zeros((6, 6))
    for dm in d["damper"][:2]:
        chi = np.radians(dm["angle_deg"])
        n = np.array([dm["splay"] * np.cos(chi), 0.0, np.sin(chi)])
        n = n if n @ np.array(dm["attach"]) < 0 else n  # the unit axis; its sign does not matter in J^T J
        r = np.array(dm["attach"])
        T = np.hstack([np.eye(3), -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])])
        J = n @ T
        add += dm["mount_stiffness"] * np.outer(J, J)
    np.testing.assert_allclose(stuck.A - slip.A, add, atol=1e-9 * np.abs(add).max())
    np.testing.assert_array_equal(stuck.D, slip.D)
    # slipping: the dampers' dashpots are absent (friction dampers without `damping`)
    ref = tubdrum.reference_machine().with_changes({"damper[0].damping": 0.0, "damper[1].damping": 0.0})
    np.testing.assert_allclose(slip.D, ref.matrices().D, atol=1e-12)
    # modes of the stuck machine: the generalized eigenproblem of (A + ΔA, M) solved here
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(stuck.M, stuck.A)).real)
    np.testing.assert_allclose(m.undamped_modes(friction="stuck").frequencies_hz, np.sqrt(lam) / (2 * np.pi), rtol=1e-9)
    assert m.modes(20.0, friction="stuck").friction == "stuck" and m.modes(20.0).friction == "slipping"
    cb = m.campbell(np.linspace(0.0, 100.0, 21), friction="stuck")
    assert cb.friction == "stuck"
    lin = m.unbalance_response(tubdrum.rpm(np.array([60.0, 1200.0])), model="linear", friction="stuck")
    assert lin.friction == "stuck" and "stuck" in repr(lin)
    assert m.audit(friction="stuck").friction == "stuck"
    assert tubdrum.reference_machine().modes(10.0).friction is None


def test_stuck_support_forces_include_the_mount():
    m = tubdrum.shipped_machine("friction")
    w = np.array([tubdrum.rpm(300.0)])
    r = m.unbalance_response(w, model="linear", friction="stuck")
    X = r.q[0]
    dm = m.to_dict()["damper"][0]
    chi = np.radians(dm["angle_deg"])
    n = np.array([dm["splay"] * np.cos(chi), 0.0, np.sin(chi)])
    u = X[:3] + np.cross(X[3:], np.array(dm["attach"]))
    expected = dm["mount_stiffness"] * n * (n @ u)  # no dashpot on this damper
    np.testing.assert_allclose(r.support_forces[0, 3], expected, rtol=1e-10)


# ---------------------------------------------------------------- studies


def test_hb_sweep_and_monte_carlo_equal_single_paths():
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 1200.0, 300))
    values = [30.0, 56.276, 90.0]
    sw = m.sweep({"damper[*].friction": values}, w, model="harmonic-balance")
    for i, f in enumerate(values):
        r = m.with_changes({"damper[*].friction": f}).unbalance_response(w)
        a = np.abs(r.at("front edge top"))
        np.testing.assert_allclose(sw.values[i], a.max(axis=0), rtol=1e-12)
    mc = m.monte_carlo(6, {"damper[*].friction": ("uniform", 0.8 * 56.276, 1.2 * 56.276)}, w, seed=3)
    for i in range(6):
        v = mc.variants[i]
        r = m.with_changes(v).unbalance_response(w)
        np.testing.assert_allclose(mc.values[i], np.abs(r.at("front edge top")).max(axis=0), rtol=1e-12)
    with pytest.raises(tubdrum.ArgumentError, match="model"):
        m.sweep({"damper[*].friction": values}, w, model="harmonc")


def test_brent_methods_agree_with_scipy():
    f = lambda x: (x - 1.3) ** 2 * (1 + 0.2 * np.sin(3 * x)) + abs(x - 1.1)
    x, fx, n = brent_minimize(f, 0.0, 4.0, xtol=1e-9)
    assert abs(x - fminbound(f, 0.0, 4.0, xtol=1e-9)) < 1e-7
    g = lambda x: np.cos(x) - x
    r, _ = brent_root(g, 0.0, 1.0, xtol=1e-14)
    assert abs(r - brentq(g, 0.0, 1.0, xtol=1e-14)) < 1e-12


def test_friction_study_trade_off_and_optimum():
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 1200.0, 300))
    st = friction_study(m, [10.0, 20.0, 40.0, 80.0, 160.0], speeds=w)
    # more friction passes more force at 1200 rpm, where the dampers slip
    assert np.all(np.diff(st.transmitted_force) > 0)
    # each value is the path's own: the force is the total support force's ellipse at 1200 rpm
    r = m.with_changes({"damper[*].friction": 40.0}).unbalance_response(w)
    f = r.total_force[-1]
    semi = np.linalg.svd(np.stack([f.real, f.imag], axis=1), compute_uv=False)[0]
    assert abs(st.transmitted_force[2] - semi) < 1e-9 * semi
    o = st.optimum
    # the optimum is a minimum of the worst normalised value: no sampled friction does better
    fine = friction_study(m, np.linspace(10.0, 160.0, 31), speeds=w, optimise=False)
    assert o["worst"] <= fine.worst.min() + 1e-9
    assert 10.0 <= o["friction"] <= 160.0
    assert st.plot() is not None and "optimum" in st.text()


# ---------------------------------------------------------------- bad inputs


def test_bad_inputs_give_clear_errors():
    m = tubdrum.shipped_machine("friction")
    w = tubdrum.rpm(np.linspace(30.0, 300.0, 20))
    with pytest.raises(tubdrum.ArgumentError, match="model.*harmonc.*harmonic-balance"):
        m.unbalance_response(w, model="harmonc")
    with pytest.raises(tubdrum.ArgumentError, match="friction.*sticky.*stuck.*slipping"):
        m.modes(10.0, friction="sticky")
    with pytest.raises(tubdrum.ArgumentError, match="friction.*sticky"):
        m.unbalance_response(w, model="linear", friction="sticky")
    rigid = oscillators(mount=(None, 5.0e4))
    with pytest.raises(tubdrum.ScenarioError, match=r"damper\[0\]\.mount_stiffness"):
        rigid.modes(10.0, friction="stuck")
    with pytest.raises(tubdrum.ArgumentError, match="increasing"):
        m.unbalance_response(w[::-1], model="harmonic-balance")
    with pytest.raises(tubdrum.ArgumentError, match="friction damper"):
        tubdrum.reference_machine().unbalance_response(w, model="harmonic-balance")
    with pytest.raises(tubdrum.ArgumentError, match="finite"):
        m.unbalance_response(np.array([10.0, np.nan]), model="harmonic-balance")
    with pytest.raises(tubdrum.ArgumentError, match="friction"):
        m.unbalance_response(w, model="harmonic-balance", friction="stuck")
    # auto picks the harmonic balance only for machines with friction dampers
    assert m.unbalance_response(w).model == "harmonic-balance"
    assert tubdrum.reference_machine().unbalance_response(w).model == "linear"


def test_cli_frf_harmonic_balance_and_friction_study(capsys, tmp_path):
    import json

    from tubdrum.cli import main

    assert main(["frf", "friction", "--speeds", "30:400:120", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model"] == "harmonic-balance" and len(out["path"]["speed_rpm"]) == 120
    assert out["path"]["folds_speed_rpm"] == [] and all(out["path"]["stable"])
    assert main(["frf", "friction", "--speeds", "30:400:40", "--model", "linear", "--friction", "stuck"]) == 0
    assert "linear (friction stuck)" in capsys.readouterr().out
    assert main(["friction", "friction", "--frictions", "20,60", "--speeds", "30:1200:200", "--json",
                 "--plot", str(tmp_path)]) == 0
    st = json.loads(capsys.readouterr().out)
    assert [r["friction"] for r in st["rows"]] == [20.0, 60.0] and 20.0 <= st["optimum"]["friction"] <= 60.0
    assert (tmp_path / "friction_tradeoff.png").exists()
    assert main(["friction", "reference"]) == 2
    assert "no friction damper" in capsys.readouterr().err
    assert main(["modes", "friction", "--friction", "stuck", "--speed", "300", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["friction"] == "stuck"
    assert main(["campbell", "friction", "--friction", "stuck", "--speeds", "0:600:31"]) == 0
    assert "friction dampers stuck" in capsys.readouterr().out
    assert main(["modes", "friction", "--friction", "sticky"]) == 2


def test_report_has_a_friction_section(tmp_path):
    from tubdrum.report import write_report

    page = write_report(tubdrum.shipped_machine("friction"), tmp_path)
    html = page.read_text(encoding="utf-8")
    assert "Friction dampers</h2>" in html and "linear, friction stuck" in html and "Brent" in html


# ---------------------------------------------------------------- a fold, followed both ways
#
# Neither the friction machine nor a one-DOF Jenkins oscillator has a fold: the Jenkins element
# softens, but it dissipates as much as it softens (k_q ≈ the loss of k_eq; a parameter search over
# k, k_m, F_f, U and h found no multi-valued amplitude). An end stop stiffens, and the harmonic
# balance includes stops by the first harmonic of their contact force: two stops at O along ±x with
# clearance c make x a one-DOF Jenkins oscillator with a symmetric dead-band spring k_c, whose
# describing function is k_c·[1 − (2/π)(asin(c/A) + (c/A)·√(1 − c²/A²))] for A > c. The resonance
# then bends to the right and folds. (z keeps a heavy friction damper and stays clear of both.)

C_STOP, K_STOP, U_FOLD = 0.005, 1.0e4, 0.03


def dead_band_machine():
    m = oscillators(friction=(10.0, 40.0), mount=(3.0e4, 3.0e4), damping=(5.0, 5.0), unbalance=U_FOLD)
    d = m.to_dict()
    d["stop"] = [{"name": f"stop {s:+g}x", "attach": [0.0, 0.0, 0.0], "clearance": C_STOP, "direction": [s, 0.0, 0.0],
                  "stiffness": K_STOP} for s in (1.0, -1.0)]
    return tubdrum.Machine.from_dict(d)


def dead_band_df(a):
    if a <= C_STOP:
        return 0.0
    r = C_STOP / a
    return K_STOP * (1 - 2 / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r * r)))


def x_equation(a, w):
    """|X|·|K − mω² + iωh + K_f(|X|) + k_db(|X|)| − U ω² for the x oscillator."""
    return a * abs(K - MASS * w * w + 5j * w + df_closed_form(10.0, 3.0e4, a) + dead_band_df(a)) - U_FOLD * w * w


def n_roots(w):
    grid = np.geomspace(1e-6, 0.2, 20000)
    g = np.array([x_equation(a, w) for a in grid])
    return int(np.count_nonzero(np.diff(np.sign(g))))


def test_a_fold_is_followed_both_ways_and_time_runs_jump_there():
    m = dead_band_machine()
    speeds = np.linspace(15.03, 30.0, 300)  # misses 20 rad/s, where the undamped y mode makes R_X singular
    r = m.unbalance_response(speeds, stops=True)
    assert r.model == "harmonic-balance" and len(r.folds) == 2
    assert len(m.unbalance_response(speeds).folds) == 0  # without the stops' forces: no fold
    w_up, w_down = r.folds  # the path meets the upper fold first, then turns back at the lower one
    assert w_up > w_down
    # every path point, on all three branches, solves the one-DOF describing-function equation
    for w, x in zip(r.path_speeds, r.q[:, 0]):
        assert abs(x_equation(abs(x), w)) <= 1e-6 * U_FOLD * w * w, (w, x)
    # the path turns back: between the folds each requested speed is visited three times
    inside = speeds[(speeds > w_down) & (speeds < w_up)]
    for w in inside[::10]:
        assert np.count_nonzero(r.path_speeds == w) == 3
        assert n_roots(w) == 3
    # outside the fold range the closed form has one amplitude: the folds are where roots merge
    assert n_roots(w_up * 1.01) == 1 and n_roots(w_down * 0.99) == 1
    # the middle branch (between the two folds along the path) is unstable, the others stable
    i_up, i_down = np.nonzero(r.is_fold)[0]
    mid = np.zeros(len(r.path_speeds), bool)
    mid[i_up + 1:i_down] = True
    assert np.all(~r.stable[mid]) and np.all(r.stable[~mid & ~r.is_fold])

    # time runs (exact model, stops as contacts): from either branch's state at a speed inside the
    # range the run stays on its branch; beyond the upper fold the upper state falls to the lower
    w_in = inside[len(inside) // 2]
    at = np.nonzero(r.path_speeds == w_in)[0]
    amps = np.abs(r.q[at, 0])
    lower, upper = r.q[at[np.argmin(amps)]], r.q[at[np.argmax(amps)]]

    def settle(w, x0, t_end=30.0):
        n_per = 8
        tr = m.simulate(tubdrum.Profile.constant(w), t_end, model="nonlinear", q0=x0.real, qdot0=(1j * w * x0).real,
                        t_eval=np.linspace(t_end - n_per * 2 * np.pi / w, t_end, 800))
        return first_harmonic_amplitude(tr.t, tr.at("O")[:, 0], w)

    a_low, a_up = settle(w_in, lower), settle(w_in, upper)
    assert abs(a_low / abs(lower[0]) - 1) < 0.05, (a_low, abs(lower[0]))
    assert abs(a_up / abs(upper[0]) - 1) < 0.05, (a_up, abs(upper[0]))
    w_out = 1.05 * w_up
    single = m.unbalance_response(np.append(speeds[speeds < w_out], w_out), stops=True)
    x_out = abs(single.q[-1, 0])
    assert n_roots(w_out) == 1 and x_out < 0.5 * abs(r.q[i_up, 0])
    a_jump = settle(w_out, r.q[i_up])
    assert abs(a_jump / x_out - 1) < 0.05, (a_jump, x_out)


def test_periodic_clearance_rejects_bad_orbits():
    """The core's periodic-orbit margins name the argument at fault: a wrong shape, too many
    harmonics, a non-finite orbit."""
    from tubdrum import _core

    m = tubdrum.shipped_machine("friction")
    w = np.array([5.0, 6.0])
    for bad, field in [(np.zeros((2, 1, 1, 3), complex), "orbits"), (np.zeros((2, 1, 3, 2), complex), "orbits"),
                       (np.zeros((2, 2, 3, 3), complex), "orbits"), (np.zeros((2, 1, 17, 3), complex), "harmonics")]:
        with pytest.raises(tubdrum.ArgumentError, match=field):
            _core.clearance_periodic(m._native, w, bad)
    nan = np.zeros((2, 1, 3, 3), complex)
    nan[1, 0, 2, 1] = np.nan
    with pytest.raises(tubdrum.NumericalError, match="not finite"):
        _core.clearance_periodic(m._native, w, nan)

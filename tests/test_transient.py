"""Time integration: profiles, integrator orders, energy, steady state, SciPy agreement, errors.

Every reference here is computed independently in the test from ``m.matrices(speed, accel)``,
``m.forcing(speed)`` and ``m.forcing_at(theta, speed, accel)`` (the theory manual's equations written out
again in NumPy), never from the transient code itself.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import tubdrum
from tubdrum import ArgumentError, Profile, ResourceError

W_TOP = tubdrum.rpm(1200.0)


# ----------------------------------------------------------------------------- helpers
def system(m):
    """M, D, A, G(ω)/ω and K_ω̇ from the public matrices (G linear in ω, A + ω̇·K_ω̇ linear in ω̇)."""
    m0 = m.matrices(0.0, 0.0)
    G1 = m.matrices(1.0, 0.0).G
    K = m.matrices(0.0, 1.0).A - m0.A
    return m0.M, m0.D, m0.A, G1, K


def energy(M, A, q, qd):
    """T + V = ½ q̇ᵀMq̇ + ½ qᵀAq per sample."""
    return 0.5 * np.einsum("ki,ij,kj->k", qd, M, qd) + 0.5 * np.einsum("ki,ij,kj->k", q, A, q)


def simpson(y, t):
    """Composite Simpson on a uniform grid with an even number of intervals."""
    h = t[1] - t[0]
    assert (len(t) - 1) % 2 == 0 and np.allclose(np.diff(t), h)
    return h / 3 * (y[0] + y[-1] + 4 * y[1:-1:2].sum() + 2 * y[2:-1:2].sum())


def conservative_dict(ref_dict):
    """The reference machine with D = 0 and no unbalance."""
    d = copy.deepcopy(ref_dict)
    for e in d["damper"]:
        if "components" in e:
            e["components"] = [0.0, 0.0, 0.0]
        else:
            e["damping"] = 0.0
    for u in d["unbalance"]:
        u["amount"] = 0.0
    return d


Q0 = np.array([2e-3, -1e-3, 3e-3, 0.01, -0.005, 0.008])


# ----------------------------------------------------------------------------- profiles
def test_profile_theta_is_the_integral_of_speed_and_accel_its_derivative():
    from scipy.integrate import quad

    pts = [(0.0, 0.0), (3.0, 9.42), (15.0, 9.42), (25.0, 41.9), (40.0, W_TOP), (55.0, 0.0)]
    for smooth in (False, True):
        p = Profile.table(pts, smooth=smooth)
        for t in (0.0, 1.7, 3.0, 14.0, 24.5, 39.0, 60.0):
            knots = [x for x, _ in pts if 0 < x < t]
            ref = quad(lambda s: float(p.speed(s)), 0.0, t, points=knots or None, limit=200, epsabs=1e-12)[0] if t > 0 else 0.0
            assert abs(p.theta(t) - ref) <= 1e-9 * max(1.0, ref)
        tt = np.array([2.0, 10.0, 20.0, 30.0, 50.0])
        e = 1e-6
        fd = (p.speed(tt + e) - p.speed(tt - e)) / (2 * e)
        assert np.allclose(p.accel(tt), fd, rtol=1e-6, atol=1e-6)
    # smooth: ω̇ is continuous (zero) at the knots, the linear ramp's is not
    ps = Profile.table(pts, smooth=True)
    assert abs(ps.accel(3.0 - 1e-7)) < 1e-4 and ps.accel(3.0) == 0.0
    # the run-up of the scenario file: 0 → 1200 rpm in 20 s, θ(20) = ½·ω_top·20
    p = Profile.from_machine(tubdrum.reference_machine())
    assert np.isclose(p.speed(20.0), W_TOP) and np.isclose(p.theta(20.0), 10.0 * W_TOP, rtol=1e-14)
    assert np.isclose(Profile.from_rpm([(0, 0), (20, 1200)]).speed(10.0), W_TOP / 2)
    assert Profile.constant(3.0).is_constant and not p.is_constant


@pytest.mark.parametrize(
    "points, word",
    [
        ([(0.0, -1.0)], "profile[0]"),
        ([(0.0, 1.0), (1.0, 2.0), (1.0, 3.0)], "profile[2]"),
        ([(0.0, 1.0), (float("nan"), 2.0)], "profile[1]"),
        ([(float(i), 1.0) for i in range(65)], "at most 64"),
        ([], "profile"),
    ],
)
def test_bad_profiles_raise_argument_error_naming_the_point(points, word):
    with pytest.raises(ArgumentError, match=word.replace("[", r"\[")):
        Profile.table(points)


# ----------------------------------------------------------------------------- orders
def _end_error(m, p, t_end, method, h, ref):
    tr = m.simulate(p, t_end, t_eval=[t_end], method=method, step=h)
    return np.max(np.abs(tr.q[-1] - ref))


@pytest.mark.parametrize(
    "method, steps, order",
    [
        ("dopri5", [0.01, 0.005, 0.0025], 5.0),
        ("newmark", [2e-3, 1e-3, 5e-4], 2.0),
        ("generalized-alpha", [2e-3, 1e-3, 5e-4], 2.0),
    ],
)
def test_measured_convergence_order(ref, method, steps, order):
    """Error at t_end against step on a smooth problem (C¹ ramp 0 → 30 rad/s over 2 s, one segment)."""
    p = Profile.smooth_ramp(2.0, 30.0)
    reference = ref.simulate(p, 2.0, t_eval=[2.0], method="dopri5", step=2.5e-4).q[-1]
    errs = np.array([_end_error(ref, p, 2.0, method, h, reference) for h in steps])
    slopes = np.log2(errs[:-1] / errs[1:])
    assert np.all(np.abs(slopes - order) < 0.3), (errs, slopes)


# ----------------------------------------------------------------------------- energy
def test_newmark_conserves_energy_undamped_unforced_to_round_off(ref_dict):
    m = tubdrum.Machine.from_dict(conservative_dict(ref_dict))
    M, D, A, G1, K = system(m)
    assert np.all(D == 0)
    h = 2e-3
    t = np.arange(0, 4001) * h
    tr = m.simulate(Profile.constant(tubdrum.rpm(600.0)), t[-1], t_eval=t, method="newmark", step=h, q0=Q0)
    e = energy(M, A, tr.q, tr.qdot)
    assert np.max(np.abs(e - e[0])) <= 1e-12 * e[0]
    # the adaptive and exact methods conserve it to their tolerance / round-off as well
    for method, tol in (("dopri5", 1e-7), ("exact", 1e-11)):
        tr = m.simulate(Profile.constant(tubdrum.rpm(600.0)), 8.0, t_eval=np.linspace(0, 8, 201), method=method,
                        rtol=1e-10, q0=Q0)
        e = energy(M, A, tr.q, tr.qdot)
        assert np.max(np.abs(e - e[0])) <= tol * e[0], method


def test_damped_energy_balance_unforced(ref_dict):
    """E(T) − E(0) = −∫ q̇ᵀDq̇ dt for the damped, unforced machine at speed (G does no work)."""
    d = copy.deepcopy(ref_dict)
    d["unbalance"][0]["amount"] = 0.0
    m = tubdrum.Machine.from_dict(d)
    M, D, A, G1, K = system(m)
    t = np.linspace(0.0, 3.0, 6001)
    tr = m.simulate(Profile.constant(tubdrum.rpm(300.0)), 3.0, t_eval=t, method="dopri5", rtol=1e-11, q0=Q0)
    e = energy(M, A, tr.q, tr.qdot)
    diss = simpson(np.einsum("ki,ij,kj->k", tr.qdot, D, tr.qdot), t)
    assert e[-1] < 0.5 * e[0]  # the test means something: most energy is gone
    assert abs(e[-1] - e[0] + diss) <= 1e-8 * e[0]


def test_energy_balance_on_a_run_up_with_forcing(ref):
    """dE/dt = q̇ᵀ(Q − Dq̇ − ω̇·K_ω̇·q) along a forced run-up (Q from forcing_at, K_ω̇ from matrices)."""
    M, D, A, G1, K = system(ref)
    p = Profile.ramp(5.0, tubdrum.rpm(375.0))  # still ramping at t_end: ω̇ is smooth on [0, t_end]
    t = np.linspace(0.0, 4.0, 16001)
    tr = ref.simulate(p, 4.0, t_eval=t, method="dopri5", rtol=1e-11)
    Q = np.array([ref.forcing_at(th, w, a) for th, w, a in zip(tr.theta, tr.speed, tr.accel)])
    power = np.einsum("ki,ki->k", tr.qdot, Q - tr.qdot @ D.T - tr.accel[:, None] * (tr.q @ K.T))
    e = energy(M, A, tr.q, tr.qdot)
    work = simpson(power, t)
    assert abs(e[-1] - e[0] - work) <= 1e-7 * np.max(e)


# ----------------------------------------------------------------------------- constant speed
def steady_state_numpy(m, w):
    mat = m.matrices(w)
    Z = mat.A - w * w * mat.M + 1j * w * (mat.G + mat.D)
    return np.linalg.solve(Z, m.forcing(w))


def test_long_constant_speed_run_converges_to_the_steady_state(ref):
    w = tubdrum.rpm(300.0)
    X = steady_state_numpy(ref, w)
    # slowest decay rate of the homogeneous solution, from the state matrix (for the run length)
    M, D, A, G1, K = system(ref)
    Mi = np.linalg.inv(M)
    As = np.block([[np.zeros((6, 6)), np.eye(6)], [-Mi @ A, -Mi @ (w * G1 + D)]])
    tau = -1.0 / np.max(np.linalg.eigvals(As).real)
    t_end = 25.0 * tau  # transient left: e^-25 ≈ 1.4e-11 of its start
    t = np.linspace(t_end - 1.0, t_end, 401)
    for method in ("dopri5", "exact"):
        tr = ref.simulate(Profile.constant(w), t_end, t_eval=t, method=method, rtol=1e-10)
        qs = np.real(X[None, :] * np.exp(1j * w * t)[:, None])
        assert np.max(np.abs(tr.q - qs)) <= 1e-7 * np.max(np.abs(X)), method
        # the envelope at the probe is the steady 0-peak amplitude |T(r) X| per direction
        r = ref.point("front edge top")
        u_ss = np.abs(X[:3] + np.cross(X[3:], r))
        env = tr.envelope("front edge top")
        assert np.allclose(env.amplitude[1:-1], u_ss, rtol=2e-3)  # sampled max: 1 − cos(π/N) with N ≈ 80


def test_exact_matches_adaptive_at_tight_tolerance(ref):
    w = tubdrum.rpm(450.0)
    t = np.linspace(0.0, 6.0, 1201)
    kw = dict(t_eval=t, q0=Q0, qdot0=-3 * Q0)
    ex = ref.simulate(Profile.constant(w), 6.0, method="auto", **kw)
    assert ex.method == "exact"
    dp = ref.simulate(Profile.constant(w), 6.0, method="dopri5", rtol=1e-13, **kw)
    scale = np.max(np.abs(ex.q))
    assert np.max(np.abs(ex.q - dp.q)) <= 1e-9 * scale
    assert np.max(np.abs(ex.qdot - dp.qdot)) <= 1e-9 * np.max(np.abs(ex.qdot))


# ----------------------------------------------------------------------------- run-up vs SciPy
def test_reference_run_up_agrees_with_scipy_dop853(ref):
    from scipy.integrate import solve_ivp

    M, D, A, G1, K = system(ref)
    (t0, n0), (t1, n1) = ref.to_dict()["operation"]["profile"]
    w0, w1 = tubdrum.rpm(n0), tubdrum.rpm(n1)
    acc = (w1 - w0) / (t1 - t0)

    def rhs(t, z):
        q, v = z[:6], z[6:]
        w = w0 + acc * t
        th = w0 * t + 0.5 * acc * t * t
        Q = ref.forcing_at(th, w, acc)
        a = np.linalg.solve(M, Q - (w * G1 + D) @ v - (A + acc * K) @ q)
        return np.concatenate([v, a])

    t = np.linspace(t0, t1, 2001)
    sol = solve_ivp(rhs, (t0, t1), np.zeros(12), method="DOP853", rtol=1e-10, atol=1e-14, t_eval=t)
    assert sol.success
    tr = ref.simulate(Profile.from_machine(ref), t1, t_eval=t)  # defaults: auto, rtol 1e-8
    assert tr.method == "dopri5"
    peak = np.max(np.abs(sol.y[:6]))
    assert np.max(np.abs(tr.q - sol.y[:6].T)) <= 1e-6 * peak
    assert np.max(np.abs(tr.qdot - sol.y[6:].T)) <= 1e-6 * np.max(np.abs(sol.y[6:]))


# ----------------------------------------------------------------------------- outputs
def test_outputs_points_support_forces_and_accelerations(ref):
    p = Profile.ramp(3.0, tubdrum.rpm(400.0))
    tr = ref.simulate(p, 3.0, t_eval=np.linspace(0, 3, 301), accelerations=True)
    assert tr.q.shape == tr.qdot.shape == tr.qddot.shape == (301, 6)
    assert tr.speed.shape == (301,) and np.allclose(tr.speed, p.speed(tr.t))
    # point kinematics: T(r) q = u + ψ × r
    r = ref.point("front edge top")
    T = np.hstack([np.eye(3), -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])])
    assert np.allclose(tr.at("front edge top"), tr.q @ T.T, rtol=0, atol=1e-15)
    # support forces: their resultant and moment about O are the elastic and damping generalized forces
    M, D, A, G1, K = system(ref)
    d = ref.to_dict()
    attach = np.array([e["attach"] for e in d["spring"]] + [e["attach"] for e in d["damper"]])
    ns = len(d["spring"])
    F = tr.support_forces
    assert F.shape == (301, len(ref.support_names), 3)
    gen_s = np.concatenate([F[:, :ns].sum(1), np.cross(attach[None, :ns], F[:, :ns]).sum(1)], axis=1)
    gen_d = np.concatenate([F[:, ns:].sum(1), np.cross(attach[None, ns:], F[:, ns:]).sum(1)], axis=1)
    assert np.allclose(gen_s, tr.q @ A.T, rtol=1e-12, atol=1e-12 * np.abs(tr.q @ A.T).max())
    assert np.allclose(gen_d, tr.qdot @ D.T, rtol=1e-12, atol=1e-12 * np.abs(tr.qdot @ D.T).max())
    # q̈ satisfies the equations of motion
    Q = np.array([ref.forcing_at(th, w, a) for th, w, a in zip(tr.theta, tr.speed, tr.accel)])
    res = tr.qddot @ M.T + tr.qdot @ D.T + tr.speed[:, None] * (tr.qdot @ G1.T) + tr.q @ A.T \
        + tr.accel[:, None] * (tr.q @ K.T) - Q
    assert np.max(np.abs(res)) <= 1e-10 * np.max(np.abs(Q))


def test_faster_run_up_passes_resonance_lower_and_later_than_steady_state(ref):
    """Envelope and peak: a ramp through resonance has no time to build the resonant steady state, so
    the lateral (x) peak at the probe drops below the steady-state one and occurs at a higher speed;
    the faster the ramp, the lower the peak."""
    w = np.linspace(1.0, tubdrum.rpm(400.0), 4000)
    ss = np.abs(tubdrum.transient.steady_state_at(ref, w, "front edge top"))[:, 0]
    peaks, speeds = [], []
    for duration in (60.0, 20.0, 5.0):  # 6.7, 20 and 80 rpm/s
        env = ref.simulate(Profile.ramp(duration, tubdrum.rpm(400.0)), duration + 2.0).envelope("front edge top")
        i = int(np.argmax(env.amplitude[:, 0]))
        peaks.append(env.amplitude[i, 0])
        speeds.append(env.speed[i])
        assert env.samples_per_revolution >= 32
    assert ss.max() > peaks[0] > peaks[1] > peaks[2]
    assert peaks[0] > 0.8 * ss.max()  # the slowest ramp comes close to steady state
    assert w[np.argmax(ss)] < speeds[0] < speeds[1]


def test_auto_reports_the_method_and_fixed_step_methods_run(ref):
    ramp = Profile.ramp(1.0, 20.0)
    assert ref.simulate(ramp, 1.0).method == "dopri5"
    assert ref.simulate(Profile.constant(20.0), 1.0).method == "exact"
    a = ref.simulate(ramp, 1.0, t_eval=[1.0], method="newmark", step=1e-4).q[-1]
    b = ref.simulate(ramp, 1.0, t_eval=[1.0], method="generalized-alpha", rho_inf=0.8, step=1e-4).q[-1]
    c = ref.simulate(ramp, 1.0, t_eval=[1.0], rtol=1e-12).q[-1]
    assert np.max(np.abs(a - c)) < 1e-5 * np.max(np.abs(c)) and np.max(np.abs(b - c)) < 1e-5 * np.max(np.abs(c))


def test_plots(ref, tmp_path):
    from tubdrum.plotting import save

    tr = ref.simulate(Profile.ramp(4.0, tubdrum.rpm(300.0)), 5.0)
    for name, fig in (("history", tr.plot()), ("envelope", tr.plot_envelope()), ("orbit", tr.plot_orbit())):
        assert save(fig, tmp_path / name).exists()


# ----------------------------------------------------------------------------- bad arguments
@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(t_end=0.0), "t_end"),
        (dict(t_end=-1.0), "t_end"),
        (dict(t_end=float("nan")), "t_end"),
        (dict(t_eval=[0.5, 0.1]), "t_eval"),
        (dict(t_eval=[0.5, 2.0]), "t_eval"),
        (dict(t_eval=[]), "t_eval"),
        (dict(rtol=0.0), "rtol"),
        (dict(rtol=-1e-6), "rtol"),
        (dict(rtol=float("inf")), "rtol"),
        (dict(rtol="tight"), "rtol"),
        (dict(atol=0.0), "atol"),
        (dict(method="rk4"), "method"),
        (dict(method="exact"), "method"),
        (dict(method="newmark", step=-1e-3), "step"),
        (dict(method="generalized-alpha", rho_inf=1.5), "rho_inf"),
        (dict(q0=[1.0, 2.0]), "q0"),
        (dict(qdot0=[np.nan] * 6), "qdot0"),
    ],
)
def test_bad_arguments_raise_argument_error_naming_it(ref, kwargs, word):
    args = dict(t_end=1.0)
    args.update(kwargs)
    t_end = args.pop("t_end")
    with pytest.raises(ArgumentError, match=word):
        ref.simulate(Profile.ramp(1.0, 10.0), t_end, **args)


def test_absurd_requests_raise_resource_error(ref):
    with pytest.raises(ResourceError, match="t_eval"):
        ref.simulate(Profile.ramp(1.0, W_TOP), 1e9)  # default sampling: ~1e12 points
    with pytest.raises(ResourceError, match="step"):
        ref.simulate(Profile.ramp(1.0, W_TOP), 1e4, method="newmark", step=1e-12, t_eval=[1.0])
    with pytest.raises(ArgumentError, match="profile"):
        ref.simulate("fast", 1.0)

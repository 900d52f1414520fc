"""The large-motion model against a sympy derivation from the Lagrangian (tests/large_motion_reference.py).

- the derivation itself, against today's linear model: at g = 0 and no preload its Jacobian at the
  drawn configuration q = 0 must be M, G + D and A + ω̇·K_ω̇ of ``m.matrices`` (docs/theory.md: "with g = 0
  and f₀ = 0 it is exactly the linear model"), and its generalized force at q = 0 the linear forcing;
- the Rust right-hand side ``m.nonlinear_acceleration`` against it at random states and times, 1e-10
  relative;
- the finite-difference Jacobian at ``m.static_equilibrium().q`` (of the sympy model, and of the Rust
  model) against ``m.matrices(speed, accel)`` with gravity, preload and tension, 1e-6 relative.

The unbalance is removed wherever the linear matrices are compared: the linear model has the whole
drum at d and drops the O(m₂·e) inertia terms (docs/theory.md), the nonlinear one has the unbalance masses
at their rotating positions.
"""

import copy

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

import tubdrum
import large_motion_reference as L

HAS_NONLINEAR = hasattr(tubdrum.Machine, "nonlinear_acceleration")
HAS_STATIC = hasattr(tubdrum.Machine, "static_equilibrium")
need_binding = pytest.mark.skipif(not HAS_NONLINEAR, reason="tubdrum.Machine.nonlinear_acceleration not built yet")
need_static = pytest.mark.skipif(not (HAS_STATIC and HAS_NONLINEAR),
                                 reason="tubdrum.Machine.static_equilibrium / nonlinear_acceleration not built yet")


def _ref_dict():
    return copy.deepcopy(tubdrum.reference_machine().to_dict())


def _machines(large):
    """name -> scenario dict. large=False: today's schema (no lengths, preload or gravity)."""
    out = {
        "reference": L.reference_large(_ref_dict(), large=large),
        "asymmetric": L.asymmetric(large=large),
    }
    # a random machine (conftest's generator: full inertia, offset drum, anchors / angles / components),
    # given lengths, unbalance masses and preload
    from conftest import random_machine_dict

    rng = np.random.default_rng(7)
    d = random_machine_dict(rng, n_springs=3, n_dampers=3, n_unb=2)
    for u in d["unbalance"]:
        u["mass"] = 0.5
        u["radius"] = u.pop("amount") / 0.5
    if large:
        d["environment"] = {"gravity": 9.81}
        for e in d["spring"] + d["damper"]:
            if "angle_deg" in e:
                e["length"] = float(rng.uniform(0.15, 0.4))
        for e in d["spring"]:
            if "components" not in e:
                e["preload"] = float(rng.uniform(0.0, 150.0))
    out["random"] = d
    return out


def _no_unbalance(d):
    d = copy.deepcopy(d)
    d["unbalance"] = []
    return d


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(np.asarray(b)).max(), 1e-300)


def test_angular_velocity_map():
    """Ω from skew(Ω) = RᵀṘ (the derivation) equals the theory manual's Ω = Rz(γ)ᵀRy(β)ᵀe_x·α̇ + Rz(γ)ᵀe_y·β̇ + e_z·γ̇."""
    rng = np.random.default_rng(3)

    def Ry(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])

    def Rz(t):
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])

    for _ in range(10):
        q, qd = rng.normal(size=6), rng.normal(size=6)
        _, b, g = q[3:]
        Om = Rz(g).T @ Ry(b).T @ [1, 0, 0] * qd[3] + Rz(g).T @ [0, 1, 0] * qd[4] + np.array([0, 0, 1.0]) * qd[5]
        np.testing.assert_allclose(L.omega_body(q, qd), Om, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", ["reference", "asymmetric", "random"])
@pytest.mark.parametrize("speed,accel", [(0.0, 0.0), (tubdrum.rpm(900.0), 0.0), (tubdrum.rpm(400.0), 6.3)])
def test_derivation_reproduces_linear_model(name, speed, accel):
    """At g = 0, f₀ = 0 the drawn configuration is the equilibrium and the Jacobian of the exact model
    there is the linear model: M, G + D (∂/∂q̇), A + ω̇·K_ω̇ (∂/∂q), whatever the element lengths
    (with zero force, ℓ₀ drops out of the Hessian). Central differences, step 1e-6: truncation
    ~h²·|F'''| ≈ 1e-12·|A|, rounding ~ε·|F|/h ≈ 1e-10·|A|, far inside 1e-7."""
    d = _no_unbalance(_machines(large=False)[name])
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d, default_length=0.3, gravity=0.0)
    M, C, K = ref.jacobians(np.zeros(6), speed, accel)
    mat = m.matrices(speed=speed, accel=accel)
    assert _rel(M, mat.M) < 1e-12
    assert _rel(C, mat.G + mat.D) < 1e-7
    assert _rel(K, mat.A) < 1e-7
    # a different ℓ₀ gives the same linear model (and the derivation is not trivially ℓ₀-blind:
    # with preload it is not, see the static-equilibrium tests)
    M2, C2, K2 = L.Reference(d, default_length=0.7, gravity=0.0).jacobians(np.zeros(6), speed, accel)
    assert _rel(K2, mat.A) < 1e-7 and _rel(C2, mat.G + mat.D) < 1e-7


@pytest.mark.parametrize("name", ["reference", "asymmetric"])
def test_derivation_reproduces_linear_forcing(name):
    """The generalized force of the unbalance point masses at q = q̇ = 0 is the linear forcing
    Q(θ, ω, ω̇) (forcing_at) up to the O(eₖ) terms the linear model drops (the moment arm e·ρ of the
    force and the masses' own polar inertia μe²); scaling every U down by 1e6 (e → e/1e6) leaves only
    those, at ~1e-6·e/|pₖ| relative."""
    d = _machines(large=False)[name]
    for u in d["unbalance"]:
        if "amount" in u:
            u["amount"] *= 1e-6
        else:
            u["radius"] *= 1e-6
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d, default_length=0.3, gravity=0.0)
    rng = np.random.default_rng(11)
    for _ in range(5):
        th, w, wd = rng.uniform(0, 2 * np.pi), rng.uniform(5, 130), rng.uniform(-15, 15)
        z = np.zeros(6)
        Q = ref.element_forces(z, z) - ref.inertial(z, z, th, w, wd)[1]
        Ql = m.forcing_at(th, w, wd)
        # the −J_p·ω̇ drive reaction on β is not small: compare all six, relative to the unbalance part
        scale = np.abs(Ql[[0, 2, 3, 5]]).max()
        assert np.abs(Q - Ql).max() < 1e-5 * scale, (Q, Ql)


def _random_state(rng):
    pose = np.concatenate([rng.uniform(-0.04, 0.04, 3), rng.uniform(-0.25, 0.25, 3)])
    rate = np.concatenate([rng.uniform(-0.8, 0.8, 3), rng.uniform(-4, 4, 3)])
    return pose, rate, rng.uniform(0, 2 * np.pi), rng.uniform(0, 130), rng.uniform(-20, 20)


@need_binding
@pytest.mark.parametrize("name", ["reference", "asymmetric", "random"])
def test_nonlinear_acceleration_matches_sympy(name):
    """Rust's right-hand side at 24 random states (translations ±4 cm, angles ±0.25 rad, rates, θ, ω,
    ω̇) against the sympy equations, 1e-10 relative to the largest acceleration component."""
    d = _machines(large=True)[name]
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d)
    rng = np.random.default_rng({"reference": 1, "asymmetric": 2, "random": 3}[name])
    worst = 0.0
    for _ in range(24):
        pose, rate, th, w, wd = _random_state(rng)
        a_rust = np.asarray(m.nonlinear_acceleration(pose, rate, th, w, wd), float)
        a_ref = ref.acceleration(pose, rate, th, w, wd)
        err = _rel(a_rust, a_ref)
        worst = max(worst, err)
        assert err < 1e-10, (name, pose, rate, th, w, wd, a_rust, a_ref)
    print(f"{name}: worst relative difference {worst:.1e}")


@need_binding
def test_nonlinear_acceleration_free_fall():
    """A check that can tell gravity's sign: the reference machine at rest in the drawn configuration,
    g = 9.81 and no preload, drum at rest: the springs carry nothing, so the tub and drum fall:
    z̈ = −g exactly (every mass has the same gravity acceleration, no element force)."""
    d = L.reference_large(_ref_dict())
    d["unbalance"] = []
    m = tubdrum.Machine.from_dict(d)
    a = np.asarray(m.nonlinear_acceleration(np.zeros(6), np.zeros(6), 0.0, 0.0, 0.0), float)
    np.testing.assert_allclose(a, [0, 0, -9.81, 0, 0, 0], atol=1e-12)


@need_static
@pytest.mark.parametrize("name", ["reference", "asymmetric", "random"])
@pytest.mark.parametrize("speed,accel", [(tubdrum.rpm(900.0), 0.0), (tubdrum.rpm(400.0), 6.3)])
def test_jacobian_at_static_equilibrium(name, speed, accel):
    """docs/theory.md: at q_s the linear model is the Jacobian of the nonlinear one. With gravity, preload
    and tension, the finite-difference Jacobian of the sympy model at Rust's q_s reproduces
    m.matrices(speed, accel): M, G + D = −∂F/∂q̇, A + ω̇·K_ω̇ = −∂F/∂q (1e-6 relative); the same for
    the Rust model (F = M_sympy(q)·q̈_rust(q)). Also q_s is an equilibrium of the sympy model."""
    d = _no_unbalance(_machines(large=True)[name])
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d)
    qs = np.asarray(m.static_equilibrium().q, float)
    z = np.zeros(6)
    # equilibrium: the static force residual against the weight scale (1e-9 of m·g)
    res = ref.element_forces(qs, z) - ref.inertial(qs, z, 0.0, 0.0, 0.0)[1]
    W = (ref.m1 + ref.m2) * ref.g
    assert np.abs(res).max() < 1e-9 * W, res
    M, C, K = ref.jacobians(qs, speed, accel, h=1e-6)
    mat = m.matrices(speed=speed, accel=accel)
    assert _rel(M, mat.M) < 1e-6, (M, mat.M)
    assert _rel(C, mat.G + mat.D) < 1e-6, (C, mat.G + mat.D)
    assert _rel(K, mat.A) < 1e-6, (K, mat.A)

    def F_rust(q, qd):
        a = np.asarray(m.nonlinear_acceleration(q, qd, 0.0, speed, accel), float)
        return ref.inertial(q, qd, 0.0, speed, accel)[0] @ a

    h = 1e-6
    Cr, Kr = np.zeros((6, 6)), np.zeros((6, 6))
    for j in range(6):
        dj = np.zeros(6)
        dj[j] = h
        Cr[:, j] = -(F_rust(qs, dj) - F_rust(qs, -dj)) / (2 * h)
        Kr[:, j] = -(F_rust(qs + dj, z) - F_rust(qs - dj, z)) / (2 * h)
    assert _rel(Cr, mat.G + mat.D) < 1e-6
    assert _rel(Kr, mat.A) < 1e-6


@need_static
@pytest.mark.parametrize("name", ["reference", "asymmetric"])
def test_forcing_at_static_equilibrium(name):
    """The linear forcing about q_s is the unbalance part of the exact generalized force there, to
    first order in U (U scaled by 1e-6; with gravity it includes each unbalance's weight at its
    rotating position). Compared with forcing_at, the part that is linear in U."""
    d = _machines(large=True)[name]
    for u in d["unbalance"]:
        if "amount" in u:
            u["amount"] *= 1e-6
        else:
            u["radius"] *= 1e-6
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d)
    qs = np.asarray(m.static_equilibrium().q, float)
    d0 = copy.deepcopy(d)
    for u in d0["unbalance"]:
        if "amount" in u:
            u["amount"] = 0.0
        else:
            u["radius"] = 0.0
    ref0 = L.Reference(d0)
    # U = 0 with every unbalance's mass kept on the axis in its plane (the balanced drum)
    m0 = tubdrum.Machine.from_dict(d0)
    rng = np.random.default_rng(5)
    z = np.zeros(6)
    for _ in range(5):
        th, w, wd = rng.uniform(0, 2 * np.pi), rng.uniform(5, 130), rng.uniform(-15, 15)
        F = lambda r: r.element_forces(qs, z) - r.inertial(qs, z, th, w, wd)[1]
        dQ = F(ref) - F(ref0)
        dQl = np.asarray(m.forcing_at(th, w, wd)) - np.asarray(m0.forcing_at(th, w, wd))
        assert np.abs(dQ - dQl).max() < 1e-5 * np.abs(dQl).max(), (dQ, dQl)
    # and the steady-state amplitude is the same forcing at ω̇ = 0: Q(t) = Re(F·e^{iθ}) (gravity's 1×
    # moment U·g included), to rounding
    for th in (0.3, 2.0, 4.4):
        np.testing.assert_allclose(np.real(m.forcing(40.0) * np.exp(1j * th)), m.forcing_at(th, 40.0, 0.0),
                                   rtol=0, atol=1e-12 * np.abs(m.forcing_at(th, 40.0, 0.0)).max())


@need_static
def test_output_maps_at_static_equilibrium():
    """The output maps about q_s (docs/theory.md: "T(r) becomes ∂p(a)/∂q at q_s"): a linear run's .at(a)
    is ∂p(a)/∂q(q_s)·q (the Jacobian from the sympy kinematics), and a nonlinear run's .pose, .q,
    .at(a) and .vibration_at(a) are the pose, pose − q_s, p(a) − a (docs/theory.md) and p(a) at the pose −
    p(a) at q_s."""
    d = L.asymmetric()
    m = tubdrum.Machine.from_dict(d)
    ref = L.Reference(d)
    qs = np.asarray(m.static_equilibrium().q, float)
    a = np.asarray(d["probe"][0]["point"], float)
    te = np.linspace(0.0, 0.3, 31)
    lin = m.simulate(tubdrum.Profile.constant(60.0), 0.3, t_eval=te, model="linear")
    J = ref.point_jacobian(qs, a)
    np.testing.assert_allclose(np.asarray(lin.at(a)), np.asarray(lin.q) @ J.T, rtol=0,
                               atol=1e-12 * np.abs(lin.at(a)).max())
    nl = m.simulate(tubdrum.Profile.constant(60.0), 0.3, t_eval=te, model="nonlinear", method="dopri5", rtol=1e-9)
    assert nl.model == "nonlinear"
    pose = np.asarray(nl.pose, float)
    np.testing.assert_allclose(np.asarray(nl.q), pose - qs, rtol=0, atol=1e-15)
    p = np.array([ref.point(q, a) for q in pose])
    np.testing.assert_allclose(np.asarray(nl.at(a)), p - a, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.asarray(nl.vibration_at(a)), p - ref.point(qs, a), rtol=0, atol=1e-14)


@need_static
def test_natural_frequencies_about_static_equilibrium():
    """The shipped hanging.toml (gravity on): the undamped natural frequencies from the sympy model's
    Jacobian at q_s (A = −∂F/∂q, M; scipy's generalized symmetric eigensolver) equal
    m.undamped_modes() to 1e-7 relative (the finite-difference Jacobian's 1e-9 error, halved by the
    square root, leaves room); and they differ from the paper's model (no gravity), or the test could
    not tell the linearisation point."""
    from pathlib import Path

    from scipy.linalg import eigh

    path = Path(tubdrum.__file__).parent / "machines" / "hanging.toml"
    if not path.exists():
        pytest.skip("no hanging.toml shipped")
    m = tubdrum.load(str(path))
    d = _no_unbalance(m.to_dict())
    ref = L.Reference(d)
    qs = np.asarray(m.static_equilibrium().q, float)
    M, _, K = ref.jacobians(qs, 0.0, 0.0)
    f_ref = np.sqrt(np.abs(eigh(0.5 * (K + K.T), M, eigvals_only=True))) / (2 * np.pi)
    f = np.sort(np.asarray(m.undamped_modes().frequencies_hz, float))
    np.testing.assert_allclose(f, np.sort(f_ref), rtol=1e-7)
    f_paper = np.sort(np.asarray(tubdrum.reference_machine().undamped_modes().frequencies_hz, float))
    print(f"hanging.toml natural frequencies {np.round(f, 4)} Hz; paper's model {np.round(f_paper, 4)} Hz")
    assert np.abs(f / f_paper - 1).max() > 0.01

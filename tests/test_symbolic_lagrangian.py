"""Independent symbolic check: the linearised equations of motion derived with sympy from the
Lagrangian of a rigid tub carrying a spinning axisymmetric drum and an unbalance point mass, in the
Cardan convention R = Rx(α)·Ry(β)·Rz(γ) of docs/theory.md, compared with M, G, K_ω̇ and Q from Rust.

The derivation knows nothing of the Rust code: kinetic energy from the exact rotation matrices,
expanded to second order in q, then Lagrange's equations. (A and D are checked against the paper's
a_ij formulas in test_matrices.py.)
"""

import functools

import numpy as np
import pytest

sp = pytest.importorskip("sympy")

import tubdrum


@functools.lru_cache(maxsize=None)
def derive():
    t, eps = sp.symbols("t epsilon")
    m1, m2, Ja, Jp, xD, yD, zD, mu, e, yk, phik = sp.symbols("m1 m2 Ja Jp xD yD zD mu e yk phik", real=True)
    J = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"J{min(i, j)}{max(i, j)}"))
    qf = [sp.Function(n)(t) for n in ("x", "y", "z", "al", "be", "ga")]
    theta = sp.Function("theta")(t)
    q = [eps * f for f in qf]
    x, y, z, al, be, ga = q

    def Rx(a):
        return sp.Matrix([[1, 0, 0], [0, sp.cos(a), -sp.sin(a)], [0, sp.sin(a), sp.cos(a)]])

    def Ry(a):
        return sp.Matrix([[sp.cos(a), 0, sp.sin(a)], [0, 1, 0], [-sp.sin(a), 0, sp.cos(a)]])

    def Rz(a):
        return sp.Matrix([[sp.cos(a), -sp.sin(a), 0], [sp.sin(a), sp.cos(a), 0], [0, 0, 1]])

    R = Rx(al) * Ry(be) * Rz(ga)
    W = (R.T * R.diff(t)).applyfunc(sp.simplify)  # body angular velocity, skew
    Om = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    u = sp.Matrix([x, y, z])
    d = sp.Matrix([xD, yD, zD])
    w = theta.diff(t)
    T1 = sp.Rational(1, 2) * m1 * (u.diff(t).T * u.diff(t))[0] + sp.Rational(1, 2) * (Om.T * J * Om)[0]
    vS = (u + R * d).diff(t)
    Omd = Om + sp.Matrix([0, w, 0])
    T2 = sp.Rational(1, 2) * m2 * (vS.T * vS)[0] + sp.Rational(1, 2) * (Omd.T * sp.diag(Ja, Jp, Ja) * Omd)[0]
    rho = sp.Matrix([sp.cos(theta + phik), 0, -sp.sin(theta + phik)])
    pu = u + R * (sp.Matrix([xD, yk, zD]) + e * rho)
    Tu = sp.Rational(1, 2) * mu * (pu.diff(t).T * pu.diff(t))[0]
    T = T1 + T2 + Tu
    # second-order Taylor expansion in eps
    T0 = T.subs(eps, 0)
    T1e = T.diff(eps).subs(eps, 0)
    T2e = T.diff(eps, 2).subs(eps, 0) / 2
    Tq = sp.expand(T0 + eps * T1e + eps**2 * T2e)
    eoms = []
    for f in qf:
        fd = f.diff(t)
        e_i = (Tq.diff(fd).diff(t) - Tq.diff(f))
        eoms.append(sp.expand(e_i))
    syms = dict(m1=m1, m2=m2, Ja=Ja, Jp=Jp, xD=xD, yD=yD, zD=zD, mu=mu, e=e, yk=yk, phik=phik, J=J, eps=eps)
    return t, qf, theta, eoms, syms


def _coeffs(eoms, qf, theta, t, syms, values):
    """Numeric M, C (q̇ coefficients), K (q coefficients) and Q at the given state values."""
    eps = syms["eps"]
    w, wd, th = sp.symbols("w wd th")
    n = 6
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    Q = np.zeros(n)
    subs_theta = {theta.diff(t, 2): wd, theta.diff(t): w, theta: th}
    for i, ei in enumerate(eoms):
        # q = ε·f: T is expanded to ε², so the equations' ε² terms are linear in f and the ε¹
        # terms are independent of f (the forcing). The unbalance mass's own O(m_u·e·d) inertia
        # terms are dropped, as docs/theory.md says.
        lin = sp.expand(ei.coeff(eps, 2)).subs(syms["mu"], 0)
        const = sp.expand(ei.coeff(eps, 1))
        for j, f in enumerate(qf):
            M[i, j] = float(lin.coeff(f.diff(t, 2)).subs(subs_theta).subs(values))
            C[i, j] = float(lin.coeff(f.diff(t)).subs({f.diff(t, 2): 0}).subs(subs_theta).subs(values))
            rest = lin.subs({g.diff(t, 2): 0 for g in qf}).subs({g.diff(t): 0 for g in qf})
            K[i, j] = float(rest.coeff(f).subs(subs_theta).subs(values))
        # generalized force: Lagrange gives d/dt ∂T/∂q̇ − ∂T/∂q = 0 ⇒ Q = −(q-independent terms)
        Q[i] = -float(const.subs(subs_theta).subs(values))
    return M, C, K, Q, (w, wd, th)


@pytest.mark.parametrize("seed", [1, 2])
def test_lagrangian_matches_rust(seed):
    t, qf, theta, eoms, syms = derive()
    rng = np.random.default_rng(seed)
    p = rng.uniform(1.0, 2.0, 3)
    qr, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    J = qr @ np.diag(p) @ qr.T
    J = 0.5 * (J + J.T)
    m1, m2 = rng.uniform(20, 60), rng.uniform(5, 15)
    Ja, Jp = rng.uniform(0.1, 0.4), rng.uniform(0.2, 0.6)
    xD, zD, yD = rng.uniform(-0.05, 0.05, 3)
    U, yk, phik_deg = rng.uniform(0.05, 0.3), rng.uniform(-0.1, 0.1), rng.uniform(0, 360)
    omega, omegadot, th = rng.uniform(10, 100), rng.uniform(-20, 20), rng.uniform(0, 2 * np.pi)

    machine = tubdrum.Machine.from_dict({
        "tub": {"mass": m1, "inertia": J.tolist()},
        "drum": {"mass": m2, "inertia": {"transverse": Ja, "polar": Jp}, "axis": [xD, zD], "center": yD},
        "unbalance": [{"amount": U, "axial": yk, "phase_deg": phik_deg}],
        "spring": [{"attach": [0.1, 0.0, 0.2], "components": [100.0, 100.0, 100.0]}],
    })
    # The unbalance is a point mass μ at radius e with U = μ·e fixed and e → 0: its own polar inertia
    # μ·e² = U·e belongs to the drum's J_p (docs/theory.md: the unbalance is part of the drum's mass).
    e_val = 1e-9
    values = {syms["m1"]: m1, syms["m2"]: m2, syms["Ja"]: Ja, syms["Jp"]: Jp, syms["xD"]: xD, syms["yD"]: yD,
              syms["zD"]: zD, syms["mu"]: U / e_val, syms["e"]: e_val, syms["yk"]: yk,
              syms["phik"]: np.deg2rad(phik_deg)}
    for i in range(3):
        for j in range(i, 3):
            values[sp.Symbol(f"J{i}{j}")] = J[i, j]
    w, wd, ths = sp.symbols("w wd th")
    M, C, K, Q, _ = _coeffs(eoms, qf, theta, t, syms, {**values, w: omega, wd: omegadot, ths: th})

    mat = machine.matrices(speed=omega, accel=omegadot)
    A0 = machine.matrices(speed=omega).A
    np.testing.assert_allclose(M, mat.M, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(C, mat.G, rtol=1e-10, atol=1e-10)
    # K from the Lagrangian is the ω̇·K_ω̇ term (no springs in T); Rust's A includes springs
    np.testing.assert_allclose(K, mat.A - A0, rtol=1e-10, atol=1e-10)
    # forcing Q(t) at angle θ, speed ω, acceleration ω̇
    q_rust = machine.forcing_at(th, omega, omegadot)
    np.testing.assert_allclose(Q, q_rust, rtol=1e-9, atol=1e-9 * np.abs(Q).max())
    # and the steady-state amplitude: Q(t) = Re(F e^{iθ}) at ω̇ = 0
    M0, C0, K0, Q0, _ = _coeffs(eoms, qf, theta, t, syms, {**values, w: omega, wd: 0.0, ths: th})
    F = machine.forcing(omega)
    np.testing.assert_allclose(Q0, np.real(F * np.exp(1j * th)), rtol=1e-9, atol=1e-9 * np.abs(Q0).max())

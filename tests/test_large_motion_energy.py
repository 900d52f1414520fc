"""Energy of the large-motion model in time (``simulate(..., model="nonlinear")``).

T and V are written here in NumPy from docs/theory.md, independently of the Rust code and of the sympy
module: with p(c) = r + R·c, the velocity of a point c moving in tub axes at ċ is ṙ + R(Ω × c + ċ),
Ω = Rz(γ)ᵀRy(β)ᵀe_x·α̇ + Rz(γ)ᵀe_y·β̇ + e_z·γ̇ (tub axes);
  T = ½m₁|ṙ|² + ½ΩᵀJ₁Ω + ½m_rest|v(d)|² + ½(Ω + ωe_y)ᵀdiag(J_a, J_p, J_a)(Ω + ωe_y) + Σ½μₖ|v(cₖ(θ))|²,
  V = g·Σ mⱼzⱼ + Σ springs [f₀(ℓ − ℓ₀) + ½k(ℓ − ℓ₀)²] + ½k_lat|(I − n₀n₀ᵀ)u|² + ½Σkᵢuᵢ²,
  P_diss = Σ h·ℓ̇² + h_lat|(I − n₀n₀ᵀ)ṗ|² + Σhᵢṗᵢ².

1. No damping, no unbalance, constant speed: the Lagrangian does not depend on t (θ does not appear
   with an axisymmetric drum, ω is constant), so the Jacobi integral T₂ + V − T₀ is conserved, where
   T₂ is T with the drum's relative spin set to 0 and T₀ = ½J_pω² a constant. (T + V itself is not:
   the drive keeps ω constant against the gyroscopic coupling and does the work T₁ = J_pωΩ_y.) A
   drawn-to-rest start does not move with U = 0, so the run first spins up (the drive reaction
   excites the tub), then holds the speed; conservation is checked on the constant-speed part.
2. With an unbalance (and damping), the balance E(t) − E(0) = ∫(τω − P_diss)dt with E = T + V and τ the
   drive torque that keeps θ prescribed: the θ-equation of the Lagrangian,
   τ = d/dt ∂T/∂ω − ∂T/∂θ + ∂V/∂θ (tests/large_motion_reference.py, Reference.drive_torque, with q̈
   from m.nonlinear_acceleration), integrated by Simpson's rule on a 0.25 ms grid (error
   ~(ωΔt)⁴/180 ≈ 4e-9 of the power at 1200 rpm).
Tolerance: the integrator runs at rtol 1e-10. The same checks on the sympy reference integrated by
SciPy DOP853 at rtol 1e-10 (atol 1e-13) close to 2.5e-10 of T₂ (1) and 1.1e-9 / 7.4e-10 of the energy
exchanged (2, without / with damping), so 1e-7 leaves two decades for another integrator's dense
output and still fails on a missing term: the unbalance mass's μe² polar inertia is 7e-3 of the
drive work, the dampers' dissipation on this run 1e-4 of the energy exchanged.
"""

import copy
import math

import numpy as np
import pytest

import tubdrum

HAS_NL = hasattr(tubdrum.Machine, "nonlinear_acceleration") and hasattr(tubdrum.Machine, "static_equilibrium")
pytestmark = pytest.mark.skipif(not HAS_NL, reason="tubdrum's nonlinear model is not built yet")


def _rot(q):
    a, b, g = q[3], q[4], q[5]
    ca, sa, cb, sb, cg, sg = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(g), math.sin(g)
    Rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    Ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    Rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    return Rx @ Ry @ Rz, Ry, Rz


def _dir(e):
    if "anchor" in e:
        v = np.asarray(e["anchor"], float) - np.asarray(e["attach"], float)
        return v / np.linalg.norm(v)
    chi, phi = math.radians(e["angle_deg"]), math.radians(e.get("rotation_deg", 0.0))
    return np.array([e.get("splay", 1.0) * math.cos(chi) * math.cos(phi), math.cos(chi) * math.sin(phi), math.sin(chi)])


def _end(e):
    a = np.asarray(e["attach"], float)
    if "anchor" in e:
        return np.asarray(e["anchor"], float)
    n = _dir(e)
    return a + e["length"] * n if n @ a >= 0 else a - e["length"] * n


class Energy:
    def __init__(self, d):
        self.d = d
        self.g = d.get("environment", {}).get("gravity", 0.0)
        J = np.asarray(d["tub"]["inertia"], float)
        self.J1 = np.diag(J) if J.ndim == 1 else J
        self.m1 = d["tub"]["mass"]
        dr = d["drum"]
        xd, zd = dr.get("axis", [0.0, 0.0])
        yd = dr.get("center", 0.0)
        self.dpt = np.array([xd, yd, zd])
        self.Jd = np.diag([dr["inertia"]["transverse"], dr["inertia"]["polar"], dr["inertia"]["transverse"]])
        m2 = dr["mass"]
        unb = d.get("unbalance", [])
        self.pts = []
        if len(unb) == 1 and "mass" not in unb[0] and unb[0].get("axial", yd) == yd:
            self.pts.append((m2, self.dpt, unb[0]["amount"] / m2, math.radians(unb[0].get("phase_deg", 0.0))))
        else:
            for u in unb:
                U = u["amount"] if "amount" in u else u["mass"] * u["radius"]
                self.pts.append((u["mass"], np.array([xd, u.get("axial", yd), zd]), U / u["mass"],
                                 math.radians(u.get("phase_deg", 0.0))))
        self.m_rest = m2 - sum(p[0] for p in self.pts)

    def _omega(self, q, qd):
        _, Ry, Rz = _rot(q)
        return Rz.T @ Ry.T @ np.array([1.0, 0, 0]) * qd[3] + Rz.T @ np.array([0, 1.0, 0]) * qd[4] + np.array([0, 0, 1.0]) * qd[5]

    def T(self, q, qd, th, w):
        R, _, _ = _rot(q)
        Om = self._omega(q, qd)
        rd = np.asarray(qd[:3])
        v = lambda c, cd: rd + R @ (np.cross(Om, c) + cd)
        T = 0.5 * self.m1 * rd @ rd + 0.5 * Om @ self.J1 @ Om
        vd = v(self.dpt, np.zeros(3))
        T += 0.5 * self.m_rest * vd @ vd
        Od = Om + np.array([0.0, w, 0.0])
        T += 0.5 * Od @ self.Jd @ Od
        for mu, c0, e, ph in self.pts:
            t = th + ph
            c = c0 + e * np.array([math.cos(t), 0.0, -math.sin(t)])
            cd = e * w * np.array([-math.sin(t), 0.0, -math.cos(t)])
            vc = v(c, cd)
            T += 0.5 * mu * vc @ vc
        return T

    def V(self, q, th):
        R, _, _ = _rot(q)
        r = np.asarray(q[:3])
        V = self.g * (self.m1 * r[2] + self.m_rest * (r + R @ self.dpt)[2])
        for mu, c0, e, ph in self.pts:
            t = th + ph
            V += self.g * mu * (r + R @ (c0 + e * np.array([math.cos(t), 0.0, -math.sin(t)])))[2]
        for s in self.d.get("spring", []):
            a = np.asarray(s["attach"], float)
            u = r + R @ a - a
            if "components" in s:
                V += 0.5 * np.asarray(s["components"]) @ (u * u)
                continue
            b = _end(s)
            l0, ell = np.linalg.norm(b - a), np.linalg.norm(b - a - u)
            V += s.get("preload", 0.0) * (ell - l0) + 0.5 * s["stiffness"] * (ell - l0) ** 2
            if s.get("lateral_stiffness", 0.0):
                n0 = _dir(s)
                Pu = u - n0 * (n0 @ u)
                V += 0.5 * s["lateral_stiffness"] * Pu @ Pu
        return V

    def P_diss(self, q, qd):
        R, _, _ = _rot(q)
        Om = self._omega(q, qd)
        P = 0.0
        for e in self.d.get("damper", []):
            a = np.asarray(e["attach"], float)
            pd = np.asarray(qd[:3]) + R @ np.cross(Om, a)
            if "components" in e:
                P += np.asarray(e["components"]) @ (pd * pd)
                continue
            p = np.asarray(q[:3]) + R @ a
            b = _end(e)
            eh = (b - p) / np.linalg.norm(b - p)
            P += e.get("damping", 0.0) * (eh @ pd) ** 2
            if e.get("lateral_damping", 0.0):
                n0 = _dir(e)
                Pp = pd - n0 * (n0 @ pd)
                P += e["lateral_damping"] * Pp @ Pp
        return P


def _machine(damping=True, unbalance=True):
    import large_motion_reference as L

    d = L.reference_large(copy.deepcopy(tubdrum.reference_machine().to_dict()), gravity=9.81,
                          spring_length=0.25, damper_length=0.3, preload=120.0)
    if not damping:
        d["damper"] = []
    if not unbalance:
        d["unbalance"] = []
    return d


def _run(d, table, t_end, dt=2.5e-4, rtol=1e-10):
    m = tubdrum.Machine.from_dict(d)
    t_eval = np.linspace(0.0, t_end, int(round(t_end / dt)) + 1)
    tr = m.simulate(tubdrum.Profile.table(table), t_end, t_eval=t_eval, model="nonlinear", method="dopri5", rtol=rtol)
    pose = np.asarray(tr.pose, float)
    rate = np.asarray(getattr(tr, "pose_rate", tr.qdot), float)  # rates of the pose coordinates
    return m, np.asarray(tr.t), pose, rate


def _profile(table):
    t = np.array([p[0] for p in table])
    w = np.array([p[1] for p in table])

    def at(tt):
        i = min(max(int(np.searchsorted(t, tt, side="right")) - 1, 0), len(t) - 2)
        acc = (w[i + 1] - w[i]) / (t[i + 1] - t[i])
        th = sum(0.5 * (w[j] + w[j + 1]) * (t[j + 1] - t[j]) for j in range(i))
        s = tt - t[i]
        return th + w[i] * s + 0.5 * acc * s * s, w[i] + acc * s, acc

    return at


def _simpson(y, dt):
    """Cumulative Simpson on an even grid (trapezoid on odd tails): ∫₀^{t_k} y."""
    out = np.zeros_like(y)
    for k in range(1, len(y)):
        if k % 2 == 0:
            out[k] = out[k - 2] + dt / 3 * (y[k - 2] + 4 * y[k - 1] + y[k])
        else:
            out[k] = out[k - 1] + dt / 2 * (y[k - 1] + y[k])
    return out


def test_jacobi_integral_conserved_without_damping_and_unbalance():
    w_top = tubdrum.rpm(600.0)
    table = [(0.0, 0.0), (1.0, w_top), (3.0, w_top)]
    d = _machine(damping=False, unbalance=False)
    m, t, pose, rate = _run(d, table, 3.0)
    E = Energy(d)
    prof = _profile(table)
    sel = t >= 1.0 + 1e-12
    H = np.array([E.T(q, qd, prof(tt)[0], 0.0) + E.V(q, prof(tt)[0]) for tt, q, qd in zip(t[sel], pose[sel], rate[sel])])
    T2 = np.array([E.T(q, qd, 0.0, 0.0) for q, qd in zip(pose[sel], rate[sel])])
    assert T2.max() > 1e-6  # the spin-up did excite the tub
    drift = np.abs(H - H[0]).max()
    print(f"T2 max {T2.max():.3e} J, Jacobi integral drift {drift:.2e} J ({drift / T2.max():.1e} of T2)")
    assert drift < 1e-7 * T2.max()
    # and the full T + V is not conserved (the check above is not trivially blind): it moves by
    # the drive's work T₁ = J_p·ω·Ω_y
    Ef = np.array([E.T(q, qd, prof(tt)[0], prof(tt)[1]) + E.V(q, prof(tt)[0]) for tt, q, qd in
                   zip(t[sel], pose[sel], rate[sel])])
    assert np.abs(Ef - Ef[0]).max() > 100 * drift


@pytest.mark.parametrize("damping", [False, True])
def test_energy_balance_with_drive_power(damping):
    """Spin-up to 1200 rpm in 2 s with the unbalance: E(t) − E(0) = ∫(τω − P_diss)."""
    import large_motion_reference as L

    table = [(0.0, 0.0), (2.0, tubdrum.rpm(1200.0))]
    d = _machine(damping=damping, unbalance=True)
    dt = 2.5e-4
    m, t, pose, rate = _run(d, table, 2.0, dt=dt)
    E = Energy(d)
    ref = L.Reference(d)
    prof = _profile(table)
    En, P = np.zeros(len(t)), np.zeros(len(t))
    for k, (tt, q, qd) in enumerate(zip(t, pose, rate)):
        th, w, wd = prof(tt)
        En[k] = E.T(q, qd, th, w) + E.V(q, th)
        qdd = np.asarray(m.nonlinear_acceleration(q, qd, th, w, wd), float)
        P[k] = ref.drive_torque(q, qd, th, w, wd, qdd) * w - (E.P_diss(q, qd) if damping else 0.0)
    W = _simpson(P, dt)
    # the test's own T, V, P_diss against the sympy module's (independent code, same physics)
    k = len(t) // 2
    th, w, _ = prof(t[k])
    Ts, Vs = ref.energy(pose[k], rate[k], th, w)
    assert Ts == pytest.approx(E.T(pose[k], rate[k], th, w), rel=1e-12)
    assert Vs == pytest.approx(E.V(pose[k], th), rel=1e-12, abs=1e-9)
    scale = np.abs(np.cumsum(np.abs(P)) * dt).max()
    err = np.abs(En - En[0] - W).max()
    print(f"damping={damping}: drive work {W[-1]:.3f} J, energy exchanged {scale:.3f} J, balance error "
          f"{err:.2e} J ({err / scale:.1e})")
    assert err < 1e-7 * scale


def test_generalized_alpha_nonlinear_is_second_order():
    """The fixed-step generalized-α of the nonlinear model (firmware use) against its dopri5 at rtol
    1e-11, on a 1 s spin-up to 60 rad/s of the reference with gravity: a second-order method's error
    falls by 4 per halved step (accepted 3–5.5; the leading term dominates when ω·h ≪ 1: the top
    natural frequency is 2.7 Hz and the drum's 60 rad/s, so ω·h ≤ 0.03 at h = 5e-4 s)."""
    import large_motion_reference as L

    d = L.reference_large(copy.deepcopy(tubdrum.reference_machine().to_dict()))
    m = tubdrum.Machine.from_dict(d)
    te = np.linspace(0.0, 1.0, 1001)
    prof = tubdrum.Profile.table([(0.0, 0.0), (1.0, 60.0)])
    u0 = np.asarray(m.simulate(prof, 1.0, t_eval=te, model="nonlinear", method="dopri5", rtol=1e-11).vibration_at("front edge top"))
    errs = []
    for h in (5e-4, 2.5e-4, 1.25e-4):
        try:
            tr = m.simulate(prof, 1.0, t_eval=te, model="nonlinear", method="generalized-alpha", step=h)
        except ValueError as e:
            if "generalized" in str(e):
                pytest.skip(f"no fixed-step nonlinear integrator yet: {e}")
            raise
        errs.append(np.abs(np.asarray(tr.vibration_at("front edge top")) - u0).max() / np.abs(u0).max())
    print("generalized-alpha errors", errs)
    assert errs[-1] < 1e-3
    for e1, e2 in zip(errs, errs[1:]):
        assert 3.0 < e1 / e2 < 5.5

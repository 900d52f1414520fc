"""Static equilibrium under gravity and preload against an independent energy minimisation.

The exact potential of docs/theory.md ("Large motion, gravity and nonlinear elements") is written here in
NumPy, with its analytic gradient, and minimised by scipy.optimize (BFGS from the drawn configuration
q = 0, then Newton steps on the gradient with a central-difference Hessian, which also shows the
minimum is stable). Then ``m.static_equilibrium()`` must give the same pose (1e-8 m / rad), the same
tensions (1e-6 relative) and weight shares that sum to 1.

Potential, with p(a) = r + R(α, β, γ)·a, R = Rx(α)Ry(β)Rz(γ):
- spring (axial): f₀(ℓ − ℓ₀) + ½k(ℓ − ℓ₀)², ℓ = |b − p(a)|, b = anchor or a ± ℓ₀n (the side away from O);
- lateral stiffness: ½k_lat|(I − n₀n₀ᵀ)(p(a) − a)|²;  components: ½Σkᵢ(p(a) − a)ᵢ²;
- gravity: g·Σ mⱼ·zⱼ with the tub at O and the drum with its unbalances "counted as part of the
  balanced drum" (docs/theory.md): the rest of the drum m₂ − Σμₖ at d and each unbalance mass μₖ on the axis
  at (x_D, yₖ, z_D) (eₖ → 0), so that the nonlinear model at rest with U = 0 stays at q_s. For the
  paper's single unbalance given by ``amount`` (μ = m₂ at y_D) that is m₂ at d.
"""

import copy
import math

import numpy as np
import pytest

scipy_opt = pytest.importorskip("scipy.optimize")

import tubdrum

HAS_STATIC = hasattr(tubdrum.Machine, "static_equilibrium")
pytestmark = pytest.mark.skipif(not HAS_STATIC, reason="tubdrum.Machine.static_equilibrium not built yet")


# ----------------------------------------------------------------------------- the potential
def _rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]]), np.array([[0, 0, 0], [0, -s, -c], [0, c, -s]])


def _ry(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]), np.array([[-s, 0, c], [0, 0, 0], [-c, 0, -s]])


def _rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), np.array([[-s, -c, 0], [c, -s, 0], [0, 0, 0]])


def rotation(q):
    """R and (∂R/∂α, ∂R/∂β, ∂R/∂γ)."""
    (X, dX), (Y, dY), (Z, dZ) = _rx(q[3]), _ry(q[4]), _rz(q[5])
    return X @ Y @ Z, (dX @ Y @ Z, X @ dY @ Z, X @ Y @ dZ)


def direction(e):
    if "anchor" in e:
        v = np.asarray(e["anchor"], float) - np.asarray(e["attach"], float)
        return v / np.linalg.norm(v)
    chi, phi = math.radians(e["angle_deg"]), math.radians(e.get("rotation_deg", 0.0))
    s = e.get("splay", 1.0)
    return np.array([s * math.cos(chi) * math.cos(phi), math.cos(chi) * math.sin(phi), math.sin(chi)])


def world_end(e):
    a = np.asarray(e["attach"], float)
    if "anchor" in e:
        return np.asarray(e["anchor"], float)
    n = direction(e)
    return a + e["length"] * n if n @ a >= 0 else a - e["length"] * n


class Potential:
    def __init__(self, d):
        self.g = d.get("environment", {}).get("gravity", 0.0)
        xd, zd = d["drum"].get("axis", [0.0, 0.0])
        yd = d["drum"].get("center", 0.0)
        m2 = d["drum"]["mass"]
        pts = [(u["mass"], np.array([xd, u.get("axial", yd), zd])) for u in d.get("unbalance", []) if "mass" in u]
        self.masses = [(d["tub"]["mass"], np.zeros(3)), (m2 - sum(m for m, _ in pts), np.array([xd, yd, zd]))] + pts
        self.W = self.g * sum(m for m, _ in self.masses)
        self.springs = d.get("spring", [])

    def value_grad(self, q):
        R, dR = rotation(q)
        r = np.asarray(q[:3])
        V, G = 0.0, np.zeros(6)

        def add(dVdp, a):  # chain rule through p(a) = r + R·a
            G[:3] += dVdp
            for j in range(3):
                G[3 + j] += dVdp @ (dR[j] @ a)

        for m, c in self.masses:
            V += self.g * m * (r + R @ c)[2]
            add(self.g * m * np.array([0.0, 0.0, 1.0]), c)
        for e in self.springs:
            a = np.asarray(e["attach"], float)
            p = r + R @ a
            u = p - a
            if "components" in e:
                k = np.asarray(e["components"], float)
                V += 0.5 * k @ (u * u)
                add(k * u, a)
                continue
            b = world_end(e)
            l0 = np.linalg.norm(b - a)
            ell = np.linalg.norm(b - p)
            ehat = (b - p) / ell
            k, f0 = e["stiffness"], e.get("preload", 0.0)
            V += f0 * (ell - l0) + 0.5 * k * (ell - l0) ** 2
            add(-(f0 + k * (ell - l0)) * ehat, a)  # ∂ℓ/∂p = −ê
            kl = e.get("lateral_stiffness", 0.0)
            if kl:
                n0 = direction(e)
                Pu = u - n0 * (n0 @ u)
                V += 0.5 * kl * Pu @ Pu
                add(kl * Pu, a)
        return V, G

    def element_forces(self, q):
        """Each spring's force on the tub (world axes) and tension (NaN for components)."""
        R, _ = rotation(q)
        out = []
        for e in self.springs:
            a = np.asarray(e["attach"], float)
            p = np.asarray(q[:3]) + R @ a
            u = p - a
            if "components" in e:
                out.append((-np.asarray(e["components"], float) * u, math.nan, None, None))
                continue
            b = world_end(e)
            l0, ell = np.linalg.norm(b - a), np.linalg.norm(b - p)
            ehat = (b - p) / ell
            f = e.get("preload", 0.0) + e["stiffness"] * (ell - l0)
            F = f * ehat
            kl = e.get("lateral_stiffness", 0.0)
            if kl:
                n0 = direction(e)
                F = F - kl * (u - n0 * (n0 @ u))
            out.append((F, f, ell, ehat))
        return out


def minimise(d):
    """scipy BFGS from q = 0 on the exact potential, Newton-polished; -> (q_s, Hessian at q_s)."""
    P = Potential(d)
    res = scipy_opt.minimize(lambda q: P.value_grad(q), np.zeros(6), jac=True, method="BFGS",
                             options=dict(gtol=1e-9, maxiter=5000))
    q = res.x
    for _ in range(4):
        H = np.zeros((6, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = 1e-6
            H[:, j] = (P.value_grad(q + dq)[1] - P.value_grad(q - dq)[1]) / 2e-6
        H = 0.5 * (H + H.T)
        q = q - np.linalg.solve(H, P.value_grad(q)[1])
    # gradient zero to rounding of the largest force (k·ℓ ~ 1e3 N times 1e-13)
    assert np.abs(P.value_grad(q)[1]).max() < 1e-9 * max(P.W, 1.0)
    assert np.linalg.eigvalsh(H).min() > 0, "not a minimum"
    return q, H


def _ref(**kw):
    d = copy.deepcopy(tubdrum.reference_machine().to_dict())
    d["environment"] = {"gravity": kw.pop("gravity", 9.81)}
    L = kw.pop("spring_length", 0.22)
    pre = kw.pop("preload", None)
    for e in d["spring"]:
        if "components" not in e:
            e["length"] = L
            if pre is not None:
                e["preload"] = pre
    for e in d["damper"]:
        if "components" not in e:
            e["length"] = 0.30
    assert not kw
    return d


def _check(d):
    m = tubdrum.Machine.from_dict(d)
    q_ref, _ = minimise(d)
    st = m.static_equilibrium()
    q = np.asarray(st.q, float)
    np.testing.assert_allclose(q, q_ref, rtol=0, atol=1e-8, err_msg=(
        "q_s differs from the minimum of the potential with the unbalance masses on the axis at their yₖ "
        "(the theory manual's rest of the drum at d): a q_s with the whole drum at d is not where the nonlinear "
        "model rests"))
    assert st.sag == pytest.approx(q[2], abs=0)
    P = Potential(d)
    forces = P.element_forces(q_ref)
    f_ref = np.array([f for _, f, _, _ in forces])
    t = np.asarray(st.tensions, float)
    assert t.shape == f_ref.shape
    axial = ~np.isnan(f_ref)
    np.testing.assert_array_equal(np.isnan(t), ~axial)
    np.testing.assert_allclose(t[axial], f_ref[axial], rtol=1e-6, atol=1e-9)
    shares = np.asarray(st.weight_shares, float)
    ns, nd = len(d.get("spring", [])), len(d.get("damper", []))
    assert shares.shape[0] >= ns + nd
    # the vertical force balance: the element shares of the weight add up to 1
    assert shares.sum() == pytest.approx(1.0, abs=1e-9)
    share_ref = np.array([F[2] for F, _, _, _ in forces]) / P.W
    np.testing.assert_allclose(shares[:ns], share_ref, rtol=0, atol=1e-7)
    np.testing.assert_allclose(shares[ns:ns + nd], 0.0, atol=1e-12)  # dashpots carry nothing at rest
    return m, st, q_ref


def test_reference_sag():
    """The reference with gravity and 0.22 m springs. A first-order estimate of the sag: vertical
    stiffness k_z = 2k·sin²75° + 2k_lat·cos²75° + k_z,bellows = 2·6000·0.9330 + 2·1200·0.0670 + 1500
    = 12857 N/m (12696 N/m without the springs' lateral stiffness); weight W = (48.2 + 12.5)·9.81 =
    595.5 N; sag ≈ −W/k_z = −46.3 mm (−46.9 mm). The exact equilibrium differs by the springs' turning
    (f/ℓ terms, ~f/(k·ℓ) ≈ 0.2 relative on the horizontal, less on the vertical) and the tilt the
    springs' offset in y gives, so within 10 % of the estimate."""
    m, st, q = _check(_ref())
    W = 60.7 * 9.81
    kz = 2 * 6000 * math.sin(math.radians(75)) ** 2 + 2 * 1200 * math.cos(math.radians(75)) ** 2 + 1500.0
    assert st.sag < 0
    assert st.sag == pytest.approx(-W / kz, rel=0.10)
    print(f"reference sag {st.sag * 1e3:.2f} mm (estimate {-W / kz * 1e3:.2f} mm), q_s = {q}, "
          f"tensions {st.tensions} N")


@pytest.mark.parametrize("length", [0.2, 0.25, 0.3, 0.4])
def test_spring_lengths(length):
    """Spring lengths across 0.2–0.4 m: the pose, tensions and shares from the minimisation."""
    _check(_ref(spring_length=length))


def test_preload_carries_the_weight():
    """Preload equal to each spring's static share of the weight at q = 0: f₀ = W/(2·sin 75°) =
    595.5/1.9319 = 308.2 N. The springs then hold the tub where it was drawn in z (sag ≈ 0: only the
    small pitch from the springs' offset y = −25.9 mm, a moment W·0.0259 = 15.4 N·m, moves O, through
    the bellows' coupling; bounded here by 1 mm, against 46 mm without preload)."""
    W = 60.7 * 9.81
    f0 = W / (2 * math.sin(math.radians(75)))
    m, st, q = _check(_ref(preload=f0))
    assert abs(st.sag) < 1e-3
    # without preload it sags by ~46 mm: the test would see a preload that is ignored
    assert abs(_check(_ref())[1].sag) > 0.03


def test_asymmetric_machine_tilts():
    """An asymmetric machine (anchors, rotated angle-form springs, offset drum, full inertia, preload):
    it tilts as well as sagging; the pose (all six) matches the minimisation."""
    import large_motion_reference as L

    d = L.asymmetric()
    m, st, q = _check(d)
    assert np.abs(q[3:]).max() > 1e-3  # a real tilt, not a round-off
    print(f"asymmetric q_s = {q}")


def test_pendulum_stiffness_of_hanging_springs():
    """A symmetric hanging machine: four vertical springs (anchors straight above the attachments),
    no lateral stiffness, no bellows. At the equilibrium they stay vertical (symmetry), each carries
    f = W/4 at length ℓ_s = ℓ₀ + (f − f₀)/k, and the lateral stiffness is pure pendulum stiffness:
    A[x,x] = Σ f/ℓ_s = W/ℓ_s (a pendulum of length ℓ_s: ω² = g/ℓ_s for the translation alone).
    Then the reference (inclined springs): A_geometric[x,x] = Σ fᵢ/ℓᵢ·(1 − êₓ²) with fᵢ, ℓᵢ, êᵢ at
    the equilibrium computed here; gravity adds nothing to x-x (a translation does not raise a mass)."""
    ell0, k = 0.3, 8000.0
    d = {
        "tub": {"mass": 50.0, "inertia": [1.6, 2.1, 1.6]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.25, "polar": 0.4}},
        "environment": {"gravity": 9.81},
        "spring": [{"attach": [sx * 0.2, sy * 0.15, 0.2], "stiffness": k,
                    "anchor": [sx * 0.2, sy * 0.15, 0.2 + ell0]} for sx in (-1, 1) for sy in (-1, 1)],
        "damper": [{"attach": [0.0, 0.0, -0.3], "damping": 100.0, "anchor": [0.0, 0.0, -0.6]}],
    }
    m, st, q = _check(d)
    W = 60.0 * 9.81
    ell_s = ell0 + (W / 4) / k
    np.testing.assert_allclose(st.tensions, W / 4, rtol=1e-9)
    np.testing.assert_allclose(q, [0, 0, -(W / 4) / k, 0, 0, 0], atol=1e-10)
    mat = m.matrices()
    assert mat.A[0, 0] == pytest.approx(W / ell_s, rel=1e-9)
    assert mat.A_geometric[0, 0] == pytest.approx(W / ell_s, rel=1e-9)
    # no gravity, no preload: no geometric part
    d0 = copy.deepcopy(d)
    d0["environment"]["gravity"] = 0.0
    assert np.abs(tubdrum.Machine.from_dict(d0).matrices().A_geometric).max() == 0.0

    d = _ref()
    m, st, q = _check(d)
    axx = 0.0
    for e, (F, f, ell, ehat) in zip(d["spring"], Potential(d).element_forces(q)):
        if ehat is not None:
            axx += f / ell * (1 - ehat[0] ** 2)
    assert m.matrices().A_geometric[0, 0] == pytest.approx(axx, rel=1e-6)
    print(f"reference: A_geometric[x,x] = {axx:.1f} N/m against the file's 2×1200 N/m stand-in")


@pytest.mark.skipif(not hasattr(tubdrum.Machine, "nonlinear_acceleration"), reason="nonlinear model not built yet")
@pytest.mark.parametrize("which", ["reference", "asymmetric"])
def test_static_equilibrium_is_at_rest_in_the_nonlinear_model(which):
    """q_s is where the nonlinear model rests: with the unbalances' eccentricities → 0 (radius × 1e-9,
    the masses kept: the theory manual's rest of the drum at d and each μₖ on the axis at yₖ) and the drum at
    rest, q̈(q_s, 0) = 0 to rounding (1e-9 of g). The asymmetric machine's unbalance masses sit at
    yₖ = 0.12 and −0.05 m, not at y_D = 0.04 m: a q_s computed with the whole drum at d is not at
    rest there (its first moment differs by Σμₖ(yₖ − y_D) = 0.019 kg·m)."""
    import large_motion_reference as L

    d = L.asymmetric() if which == "asymmetric" else _ref()
    for u in d["unbalance"]:
        if "radius" in u:
            u["radius"] *= 1e-9
        else:
            u["amount"] *= 1e-9
    m = tubdrum.Machine.from_dict(d)
    qs = np.asarray(m.static_equilibrium().q, float)
    a = np.asarray(m.nonlinear_acceleration(qs, np.zeros(6), 0.0, 0.0, 0.0), float)
    assert np.abs(a).max() < 1e-9 * 9.81, (
        f"the balanced drum accelerates from rest at q_s: q̈ = {a} (q_s computed with a different mass "
        "distribution from the nonlinear model's)")


@pytest.mark.parametrize("k,length", [(2000.0, 0.25), (800.0, 0.4)])
def test_soft_springs_large_sag(k, length):
    """Soft springs (k = 2000 and 800 N/m instead of 6000): the tub sinks by 0.11 and 0.20 m and pitches
    by 0.10 and 0.29 rad (the drawn-configuration estimate −W/k_z, k_z = 2k·sin²75° + 2·1200·cos²75°
    + 1500, gives −0.110 and −0.189 m: at 800 N/m the springs' turning adds 7 %, and the pitch is
    17°), far outside the linear range. The load continuation must land on the minimum that BFGS
    from q = 0 finds."""
    d = _ref(spring_length=length)
    for e in d["spring"]:
        if "components" not in e:
            e["stiffness"] = k
    m, st, q = _check(d)
    assert st.sag < -0.1 and abs(q[3]) > 0.09


def test_shipped_hanging_machine():
    """The shipped hanging.toml (the reference with gravity, springs without the lateral stand-in):
    its q_s, tensions and shares against the minimisation, and its pendulum stiffness from tension."""
    from pathlib import Path

    path = Path(tubdrum.__file__).parent / "machines" / "hanging.toml"
    if not path.exists():
        pytest.skip("no hanging.toml shipped")
    d = tubdrum.load(str(path)).to_dict()
    m, st, q = _check(d)
    axx = sum(f / ell * (1 - eh[0] ** 2) for _, f, ell, eh in Potential(d).element_forces(q) if eh is not None)
    assert m.matrices().A_geometric[0, 0] == pytest.approx(axx, rel=1e-6)
    print(f"hanging.toml: sag {st.sag * 1e3:.2f} mm, tensions {st.tensions} N, A_geometric[x,x] {axx:.1f} N/m")

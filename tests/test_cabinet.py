"""The cabinet on its feet: the 12-coordinate linear model against independent assemblies written
here (numpy, from the scenario's numbers), the static foot loads against the weight, the walking
margins against their definition, the grounded limit, and the scenario's rules."""

import copy

import numpy as np
import pytest

import tubdrum
from tubdrum import ScenarioError
from tubdrum.errors import ArgumentError

TAU = 2.0 * np.pi


def skew(r):
    x, y, z = r
    return np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]], float)


def T(r):
    """T(r) = [I | −[r]×]: a body point at offset r moves by T(r)·q."""
    return np.hstack([np.eye(3), -skew(np.asarray(r, float))])


FEET = [("front left", -0.27, 0.23), ("front right", 0.27, 0.23), ("back left", -0.27, -0.26), ("back right", 0.27, -0.26)]


def zero_g_scenario():
    """A tub without gravity in a cabinet with a full inertia tensor, elements given by anchors
    (their cabinet ends), a lateral stiffness, a components bellows, off-centre drum and two
    unbalances, and feet of unequal stiffness: every term of the assembly is exercised."""
    d = {
        "name": "independent-assembly machine",
        "tub": {"mass": 40.0, "inertia": [[1.5, 0.05, -0.02], [0.05, 2.0, 0.03], [-0.02, 0.03, 1.6]]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.3, "polar": 0.45}, "axis": [0.01, -0.02], "center": 0.03},
        "unbalance": [{"amount": 0.1, "axial": 0.05, "phase_deg": 0.0}, {"amount": 0.04, "axial": -0.08, "phase_deg": 120.0}],
        "spring": [
            {"name": "s1", "attach": [-0.2, -0.03, 0.22], "anchor": [-0.26, -0.02, 0.43], "stiffness": 6000.0,
             "lateral_stiffness": 800.0},
            {"name": "s2", "attach": [0.2, -0.03, 0.22], "anchor": [0.25, -0.05, 0.44], "stiffness": 6500.0},
            {"name": "bellows", "attach": [0.0, 0.2, 0.05], "components": [400.0, 3000.0, 1500.0]},
        ],
        "damper": [
            {"name": "d1", "attach": [-0.15, -0.06, -0.25], "anchor": [-0.08, -0.06, -0.43], "damping": 175.0},
            {"name": "d2", "attach": [0.15, -0.06, -0.25], "anchor": [0.09, -0.04, -0.44], "damping": 160.0,
             "lateral_damping": 20.0},
            {"name": "bellows", "attach": [0.0, 0.2, 0.05], "components": [36.0, 150.0, 100.0]},
        ],
        "probe": [{"name": "front edge top", "point": [0.0, 0.175, 0.3]}],
        "cabinet": {"mass": 25.0, "inertia": [[3.0, 0.1, 0.05], [0.1, 3.2, -0.08], [0.05, -0.08, 2.2]],
                    "center": [0.01, -0.015, -0.02]},
        "foot": [{"name": n, "point": [x, y, -0.45], "stiffness": [8e4 + 1e4 * i, 9e4, 4.5e5 - 3e4 * i],
                  "damping": [130.0, 120.0 + 5 * i, 720.0], "friction_coefficient": 0.6}
                 for i, (n, x, y) in enumerate(FEET)],
    }
    return d


def independent(d, omega, accel=0.0):
    """M, G(ω), D, A + ω̇·K_ω̇ and F(ω) of a g = 0 scenario with a cabinet, assembled here."""
    m1, m2 = d["tub"]["mass"], d["drum"]["mass"]
    J1 = np.array(d["tub"]["inertia"], float)
    ja, jp = d["drum"]["inertia"]["transverse"], d["drum"]["inertia"]["polar"]
    xd, zd = d["drum"]["axis"]
    dd = np.array([xd, d["drum"]["center"], zd])
    S = skew(dd)
    M = np.zeros((12, 12))
    M[:3, :3] = (m1 + m2) * np.eye(3)
    M[:3, 3:6] = m2 * S.T
    M[3:6, :3] = m2 * S
    M[3:6, 3:6] = J1 + np.diag([ja, jp, ja]) + m2 * S.T @ S
    c = np.array(d["cabinet"]["center"], float)
    M[6:9, 6:9] = d["cabinet"]["mass"] * np.eye(3)
    M[9:, 9:] = np.array(d["cabinet"]["inertia"], float)
    G = np.zeros((12, 12))
    G[3, 5], G[5, 3] = -jp * omega, jp * omega
    K_wd = np.zeros((12, 12))
    K_wd[3, 5] = -jp

    def tensor(e, axial_key, lat_key):
        if "components" in e:
            return np.diag(e["components"]), np.asarray(e["attach"], float)
        a, b = np.asarray(e["attach"], float), np.asarray(e["anchor"], float)
        n = (b - a) / np.linalg.norm(b - a)
        P = np.outer(n, n)
        return e[axial_key] * P + e.get(lat_key, 0.0) * (np.eye(3) - P), b

    A = np.zeros((12, 12))
    D = np.zeros((12, 12))
    links = []
    for kind, key, lat, target in (("spring", "stiffness", "lateral_stiffness", A), ("damper", "damping", "lateral_damping", D)):
        for e in d[kind]:
            K, b = tensor(e, key, lat)
            L = np.hstack([T(e["attach"]), -T(b - c)])
            target += L.T @ K @ L
            links.append((kind == "damper", K, L))
    feet = []
    for f in d["foot"]:
        Tf = np.hstack([np.zeros((3, 6)), T(np.asarray(f["point"], float) - c)])
        A += Tf.T @ np.diag(f["stiffness"]) @ Tf
        D += Tf.T @ np.diag(f["damping"]) @ Tf
        feet.append((np.diag(f["stiffness"]), np.diag(f["damping"]), Tf))
    F = np.zeros(12, complex)
    for u in d["unbalance"]:
        p = np.array([xd, u["axial"], zd])
        v = u["amount"] * omega**2 * np.exp(1j * np.radians(u["phase_deg"])) * np.array([1.0, 0.0, 1.0j])
        F[:3] += v
        F[3:6] += np.cross(p, v)
    return M, G, D, A + accel * K_wd, F, links, feet


def rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(np.asarray(b))), 1e-300)


# ------------------------------------------------------------------------------------- assembly
def test_matrices_and_steady_state_match_an_independent_assembly():
    d = zero_g_scenario()
    m = tubdrum.Machine.from_dict(d)
    assert m.has_cabinet and m.foot_names == [f[0] for f in FEET]
    w, acc = 70.0, 3.5
    M, G, D, A, F, links, feet = independent(d, w, acc)
    mat = m.matrices(w, acc)
    for name, mine, ref in (("M", mat.M, M), ("G", mat.G, G), ("D", mat.D, D), ("A", mat.A, A)):
        assert mine.shape == (12, 12)
        assert rel(mine, ref) < 1e-9, name
    assert rel(m.forcing(w), F) < 1e-9
    assert np.max(np.abs(mat.A_geometric)) == 0.0  # no gravity, no preload
    speeds = np.array([5.0, 12.0, 30.0, 70.0, 120.0])
    r = m.unbalance_response(speeds)
    assert r.model.startswith("linear, 12 coordinates")
    for k, s in enumerate(speeds):
        M, G, D, A, F, links, feet = independent(d, s)
        X = np.linalg.solve(A - s * s * M + 1j * s * (G + D), F)
        assert rel(r.q[k], X) < 1e-9
        # the tub point's absolute motion, lever arms included
        p = np.array(d["probe"][0]["point"])
        assert rel(r.at("front edge top")[k], T(p) @ X[:6]) < 1e-9
        # the floor's reaction on each foot: −(K + iωH)·T(f − c)·X_cab
        ff = np.array([-(Kf + 1j * s * Hf) @ (Tf @ X) for Kf, Hf, Tf in feet])
        assert rel(r.foot_forces[k], ff) < 1e-9
        # each element's force on the cabinet: K·(u_tub(a) − u_cab(b)) (dampers iω·H·(...))
        sf = np.array([(1j * s if damper else 1.0) * K @ (L @ X) for damper, K, L in links])
        assert rel(r.support_forces[k], sf) < 1e-9
    # the cabinet's dynamic equilibrium: the floor and the elements move it, −ω² m_c x_c
    k = 2
    lhs = r.foot_forces[k].sum(axis=0) + r.support_forces[k].sum(axis=0)
    assert rel(lhs, -speeds[k] ** 2 * d["cabinet"]["mass"] * r.q[k, 6:9]) < 1e-8


def test_undamped_and_gyroscopic_modes_match_numpy():
    d = zero_g_scenario()
    m = tubdrum.Machine.from_dict(d)
    M, G, D, A, _, _, _ = independent(d, 0.0)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(M, A)).real)
    um = m.undamped_modes()
    assert um.shapes.shape == (12, 12)
    assert rel(um.frequencies_hz, np.sqrt(lam) / TAU) < 1e-9
    assert rel(um.shapes.T @ M @ um.shapes, np.eye(12)) < 1e-9
    w = 90.0
    M, G, D, A, _, _, _ = independent(d, w)
    S = np.block([[np.zeros((12, 12)), np.eye(12)], [-np.linalg.solve(M, A), -np.linalg.solve(M, G + D)]])
    ev = np.linalg.eigvals(S)
    ev = np.sort_complex(ev[ev.imag > 0])
    cm = m.modes(w)
    assert cm.shapes.shape[0] == 12 and len(cm.eigenvalues) == 12
    assert rel(np.sort(np.abs(cm.eigenvalues)), np.sort(np.abs(ev))) < 1e-9
    for k, lam in enumerate(cm.eigenvalues):  # each shape solves the quadratic problem
        phi = cm.shapes[:, k]
        res = (lam * lam * M + lam * (G + D) + A) @ phi
        assert np.linalg.norm(res) < 1e-8 * np.linalg.norm(A) * np.linalg.norm(phi)
        assert abs(np.conj(phi) @ M @ phi - 1.0) < 1e-9
    assert set(cm.dominant) >= {"cabinet_z"}


def test_campbell_critical_speeds_are_roots_and_match_the_hermitian_cross_check():
    m = tubdrum.shipped_machine("cabinet")
    w = tubdrum.rpm(np.linspace(20.0, 1200.0, 120))
    cb = m.campbell(w, cross_check=True)
    assert cb.frequencies_hz.shape == (120, 12) and cb.energy.shape == (120, 12, 12)
    assert len(cb.critical) >= 6
    for c in cb.critical:  # f_d(ω) = ω/2π on the branch, and the mode solves the problem there
        assert abs(c.frequency_hz - c.speed / TAU) < 1e-9 * c.speed
        mat = m.matrices(c.speed)
        res = (c.eigenvalue**2 * mat.M + c.eigenvalue * (mat.G + mat.D) + mat.A) @ c.shape
        assert np.linalg.norm(res) < 1e-7 * np.linalg.norm(mat.A) * np.linalg.norm(c.shape)
    # light damping: the damped critical speeds lie near the undamped ones of the Hermitian problem
    und = cb.undamped_critical_speeds[1.0]
    for c in cb.critical:
        assert np.min(np.abs(und - c.speed)) < 0.25 * c.speed


# ------------------------------------------------------------------------------------- gravity
def potential12(d, q, g):
    """The exact potential of tub + cabinet (hanging springs, components bellows, feet, gravity),
    written here: the tub pose q[:6] (Cardan R = Rx·Ry·Rz), the cabinet's q[6:] about its centre."""
    def R(a):
        ca, sa, cb, sb, cg, sg = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), np.cos(a[2]), np.sin(a[2])
        rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
        return rx @ ry @ rz

    rt, Rt = q[:3], R(q[3:6])
    c = np.array(d["cabinet"]["center"], float)
    rc, Rc = q[6:9], R(q[9:12])
    tub = lambda a: rt + Rt @ np.asarray(a, float)  # noqa: E731
    cab = lambda b: c + rc + Rc @ (np.asarray(b, float) - c)  # noqa: E731
    V = 0.0
    for e in d["spring"]:
        a = np.asarray(e["attach"], float)
        if "components" in e:
            u = tub(a) - cab(a)
            V += 0.5 * np.sum(np.asarray(e["components"]) * u * u)
            continue
        chi, phi = np.radians(e["angle_deg"]), np.radians(e.get("rotation_deg", 0.0))
        n = np.array([e.get("splay", 1.0) * np.cos(chi) * np.cos(phi), np.cos(chi) * np.sin(phi), np.sin(chi)])
        if n @ a < 0:
            n = -n
        b = a + e["length"] * n
        ell = np.linalg.norm(cab(b) - tub(a))
        V += 0.5 * e["stiffness"] * (ell - e["length"]) ** 2
    for f in d["foot"]:
        p = np.asarray(f["point"], float)
        u = cab(p) - p
        V += 0.5 * np.sum(np.asarray(f["stiffness"]) * u * u)
    m1, m2, mc = d["tub"]["mass"], d["drum"]["mass"], d["cabinet"]["mass"]
    dd = np.array([d["drum"]["axis"][0], d["drum"].get("center", 0.0), d["drum"]["axis"][1]])
    V += g * (m1 * rt[2] + m2 * tub(dd)[2] + mc * (c + rc)[2])
    return V


def fd_hessian(f, x, h=1e-5):
    n = len(x)
    H = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            def at(si, sj):
                y = x.copy()
                y[i] += si * h
                y[j] += sj * h
                return f(y)
            H[i, j] = H[j, i] = (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1)) / (4 * h * h)
    return H


def test_gravity_stiffness_is_the_hessian_of_the_two_body_potential():
    """With gravity, A is the Hessian of the tub + cabinet potential (written above) at the tub's
    equilibrium relative to the drawn cabinet, plus the feet's load terms −Σ F_foot·∂²p_f/∂ψ² of the
    cabinet sagged on its feet (the first-order choice: the feet carry the weight)."""
    m = tubdrum.shipped_machine("cabinet")
    d = m.to_dict()
    g = d["environment"]["gravity"]
    q_tub = tubdrum.shipped_machine("hanging").static_equilibrium().q  # the same tub, cabinet drawn
    x0 = np.concatenate([q_tub, np.zeros(6)])
    f = lambda x: potential12(d, x, g)  # noqa: E731
    grad = np.array([(f(x0 + 1e-6 * e) - f(x0 - 1e-6 * e)) / 2e-6 for e in np.eye(12)])
    assert np.max(np.abs(grad[:6])) < 1e-4  # the tub is in equilibrium (N, N m)
    H = fd_hessian(f, x0)
    # the feet's load terms at the sag: F·∂²p/∂ψ² from finite differences of the rotation
    st = m.static_equilibrium()
    c = np.array(d["cabinet"]["center"])
    load = np.zeros((12, 12))
    for F, ft in zip(st.foot_forces, d["foot"]):
        r = np.asarray(ft["point"]) - c
        pf = lambda y: potential_point(y, r)  # noqa: E731
        load[9:, 9:] -= fd_hessian(lambda y: F @ pf(y), np.zeros(3), 1e-4)
    A = m.matrices().A
    assert rel(A, H + load) < 2e-6
    assert rel(A, A.T) < 1e-12


def potential_point(a, r):
    ca, sa, cb, sb, cg, sg = np.cos(a[0]), np.sin(a[0]), np.cos(a[1]), np.sin(a[1]), np.cos(a[2]), np.sin(a[2])
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
    return rx @ ry @ rz @ r


def test_static_foot_loads_carry_the_weight_and_balance_the_moments():
    m = tubdrum.shipped_machine("cabinet")
    d = m.to_dict()
    st = m.static_equilibrium()
    g = d["environment"]["gravity"]
    m1, m2, mc = d["tub"]["mass"], d["drum"]["mass"], d["cabinet"]["mass"]
    W = g * (m1 + m2 + mc)
    assert st.q.shape == (12,) and st.foot_forces.shape == (4, 3)
    assert np.all(st.foot_forces[:, 2] > 0)
    assert abs(st.foot_forces[:, 2].sum() - W) < 1e-9 * W
    assert np.max(np.abs(st.foot_forces[:, :2].sum(axis=0))) < 1e-9 * W
    # moments about the origin: the feet's reactions, the cabinet's weight at its centre and the tub
    # and drum's weight at the tub's equilibrium position (relative to the drawn cabinet)
    q_tub = tubdrum.shipped_machine("hanging").static_equilibrium().q
    mom = sum(np.cross(ft["point"], F) for ft, F in zip(d["foot"], st.foot_forces))
    mom += np.cross(d["cabinet"]["center"], [0, 0, -g * mc]) + np.cross(q_tub[:3], [0, 0, -g * (m1 + m2)])
    assert np.max(np.abs(mom)) < 1e-9 * W
    # the elements' shares of the tub's weight sum to 1, the feet's shares of the machine's too
    ns = len(d["spring"]) + len(d["damper"])
    assert abs(st.weight_shares[:ns].sum() - 1.0) < 1e-9
    assert abs(st.weight_shares[ns:].sum() - 1.0) < 1e-12
    # the front feet carry more: the centre of mass lies forward of the feet's centre
    assert st.foot_forces[0, 2] > st.foot_forces[2, 2]


# ------------------------------------------------------------------------------------- walking
def light_machine():
    """The shipped machine with an 8 kg cabinet on feet of μ = 0.35: it walks in its speed range."""
    d = tubdrum.shipped_machine("cabinet").to_dict()
    d["cabinet"]["mass"] = 8.0
    for f in d["foot"]:
        f["friction_coefficient"] = 0.35
    return tubdrum.Machine.from_dict(d)


def test_walking_margins_match_their_definition_on_a_phase_grid():
    m = light_machine()
    speeds = tubdrum.rpm(np.linspace(60.0, 1200.0, 400))
    wk = m.walking(speeds)
    r = m.unbalance_response(speeds)
    st = m.static_equilibrium()
    mus = np.array([f["friction_coefficient"] for f in m.to_dict()["foot"]])
    pts = np.array([f["point"] for f in m.to_dict()["foot"]])
    arm = pts[:, :2] - pts[:, :2].mean(axis=0)
    rad = np.linalg.norm(arm, axis=1)
    th = np.linspace(0.0, TAU, 7201)
    e = np.exp(1j * th)
    for k in range(0, len(speeds), 8):
        F = st.foot_forces[None, :, :, None] + np.real(r.foot_forces[k][None, :, :, None] * e[None, None, None, :])
        F = F[0]  # (n_feet, 3, phases)
        N, Ft = F[:, 2, :], np.hypot(F[:, 0, :], F[:, 1, :])
        grid = (mus[:, None] * N - Ft).min(axis=1)
        # the refined minimum is below the grid's and within its resolution
        assert np.all(wk.margin[k] <= grid + 1e-9)
        assert np.all(grid - wk.margin[k] < 1e-4 * (1 + np.abs(grid)))
        assert np.allclose(wk.min_normal[k], N.min(axis=1), atol=1e-5 * np.abs(N).max())
        cap = (mus[:, None] * rad[:, None] * np.maximum(N, 0)).sum(axis=0)
        mz = (arm[:, 0:1] * F[:, 1, :] - arm[:, 1:2] * F[:, 0, :]).sum(axis=0)
        yaw = (cap - np.abs(mz)).min()
        assert wk.yaw_margin[k] <= yaw + 1e-9 and yaw - wk.yaw_margin[k] < 1e-4 * (1 + abs(yaw))
    assert np.array_equal(wk.lift_off, wk.min_normal <= 0)
    # it walks, and the walking speed is the first zero crossing, interpolated
    assert wk.walk_speed is not None and speeds[0] < wk.walk_speed < speeds[-1]
    first = min(np.nanmin(wk.slip_speeds), np.nanmin(np.where(np.isfinite(wk.lift_off_speeds), wk.lift_off_speeds, np.inf)),
                np.inf if wk.yaw_slip_speed is None else wk.yaw_slip_speed)
    assert wk.walk_speed == first
    # the crossing is refined between grid speeds: the margin changes sign across it, and nothing
    # walks on a fine grid below it
    j = int(np.nanargmin(wk.slip_speeds))
    ws = wk.slip_speeds[j]
    across = m.walking(np.array([ws * (1 - 1e-7), ws * (1 + 1e-7)]))
    assert across.margin[0, j] > 0 >= across.margin[1, j]
    below = m.walking(np.linspace(speeds[0], ws * (1 - 1e-6), 2000))
    assert below.walk_speed is None
    assert "walks from" in wk.verdict


def test_a_small_unbalance_does_not_walk():
    d = tubdrum.shipped_machine("cabinet").to_dict()
    d["unbalance"][0]["amount"] = 0.0185
    wk = tubdrum.Machine.from_dict(d).walking()
    assert wk.walk_speed is None and np.all(wk.margin > 0) and np.all(wk.yaw_margin > 0)
    assert np.all(np.isnan(wk.slip_speeds)) and "does not walk" in wk.verdict
    # without unbalance the feet carry only their static loads: the margin is μ·N_s at every speed
    d["unbalance"][0]["amount"] = 0.0
    wk0 = tubdrum.Machine.from_dict(d).walking()
    assert np.allclose(wk0.margin, 0.6 * wk0.static_normal[None, :], rtol=1e-12)


def test_walking_objective_of_the_optimiser():
    """The optimiser's walking objective: the feet's friction utilisation by the vibration. A
    heavier cabinet on grippier feet stops the shipped machine walking; the figures are the
    optimised machine's own."""
    from tubdrum.cabinet import friction_utilisation
    from tubdrum.optimize import optimize

    m = tubdrum.shipped_machine("cabinet")
    w = tubdrum.rpm(np.linspace(20.0, 1200.0, 60))
    r = optimize(m, {"cabinet.mass": (15.0, 40.0), "foot[*].friction_coefficient": (0.4, 0.8)},
                 objective="walking_margin", speeds=w, maxiter=3, popsize=4, polish=False, seed=1)
    assert r.before["walk_speed_rpm"] is not None and r.before["friction_utilisation"] >= 1.0
    assert r.after["friction_utilisation"] < 1.0 <= r.before["friction_utilisation"]
    assert r.after["walk_speed_rpm"] is None and r.after["min_margin_n"] > 0
    wk = r.machine.walking(np.linspace(w[0], w[-1], 4 * w.size - 3))
    assert friction_utilisation(wk) == pytest.approx(r.after["friction_utilisation"], rel=1e-12)
    # the utilisation is the share of μ·N_s the vibration takes: from the margins, by hand (the
    # refined minima are at most the grid's)
    cap = wk.friction_coefficients * wk.static_normal
    assert np.all(wk.min_margin <= wk.margin.min(axis=0)) and wk.min_yaw_margin <= wk.yaw_margin.min()
    assert np.max(1.0 - wk.margin / cap[None, :]) <= r.after["friction_utilisation"] + 1e-12
    # on the start machine the refined minimum finds the narrow resonance the grid steps over
    w0 = m.walking(w)
    assert w0.margin.min() > 0 > w0.min_margin.min() and w0.walk_speed is not None
    assert "walking_margin" in r.summary() or "friction utilisation" in r.summary()


def test_results_print_short():
    m = tubdrum.shipped_machine("cabinet")
    w = np.linspace(1.0, 130.0, 2001)
    for obj in (m.walking(w), m.unbalance_response(w), m.campbell(np.linspace(0.0, 130.0, 101)), m.modes(50.0),
                m.static_equilibrium(), m.matrices(10.0)):
        assert 0 < len(repr(obj)) <= 1000, type(obj).__name__


def test_warnings_where_a_user_could_mean_it():
    from tubdrum.cabinet import warnings

    assert warnings(tubdrum.shipped_machine("cabinet")) == []
    assert any("without gravity" in w for w in warnings(tubdrum.Machine.from_dict(zero_g_scenario())))
    d = tubdrum.shipped_machine("cabinet").to_dict()
    d["foot"][2]["stiffness"] = [8e4, 8e4, 6e3]  # a soft back foot: the other diagonal carries the machine
    m = tubdrum.Machine.from_dict(d)
    st = m.static_equilibrium().foot_forces[:, 2]
    assert st[2] < 0.1 * st.mean() and st[2] > 0
    assert any("'back left'" in w and "lifts at the first shake" in w for w in warnings(m))


def test_walking_needs_gravity_and_a_cabinet():
    d = zero_g_scenario()
    with pytest.raises(ArgumentError, match="gravity"):
        tubdrum.Machine.from_dict(d).walking([1.0, 2.0])
    with pytest.raises(ArgumentError, match="cabinet"):
        tubdrum.shipped_machine("hanging").walking([1.0, 2.0])
    with pytest.raises(ArgumentError, match="ascending"):
        tubdrum.shipped_machine("cabinet").walking([2.0, 1.0])


# ------------------------------------------------------------------------------------- grounded limit
@pytest.mark.parametrize("base,friction", [("reference", None), ("hanging", None), ("friction", "stuck"),
                                           ("friction", "slipping")])
def test_infinitely_heavy_stiffly_footed_cabinet_reproduces_the_grounded_machine(base, friction):
    grounded = tubdrum.shipped_machine(base)
    d = grounded.to_dict()
    d["cabinet"] = {"mass": 1e6, "inertia": [1e6, 1e6, 1e6], "center": [0.0, 0.0, 0.0]}
    d["foot"] = [{"point": [x, y, -0.45], "stiffness": [1e12] * 3, "damping": [0.0] * 3, "friction_coefficient": 0.6}
                 for _, x, y in FEET]
    m = tubdrum.Machine.from_dict(d)
    if friction is not None:  # the friction dampers taken stuck (k_m in place of the slider) or slipping
        grounded, m = grounded.with_friction_state(friction), m.with_friction_state(friction)
    f6 = grounded.undamped_modes().frequencies_hz
    f12 = m.undamped_modes().frequencies_hz
    assert rel(f12[:6], f6) < 1e-6 and f12[6] > 10 * f6[-1]
    w = tubdrum.rpm(400.0)
    c6, c12 = grounded.modes(w), m.modes(w)
    assert rel(np.sort(np.abs(c12.eigenvalues))[:6], np.sort(np.abs(c6.eigenvalues))) < 1e-6
    assert c12.whirl[:len(c6.whirl)] == c6.whirl and np.allclose(c12.whirl_index[:len(c6.whirl)], c6.whirl_index, atol=1e-6)
    speeds = tubdrum.rpm(np.linspace(30.0, 1200.0, 40))
    lin = {} if friction is None else {"model": "linear"}
    r6, r12 = grounded.unbalance_response(speeds, **lin), m.unbalance_response(speeds, **lin)
    assert rel(r12.q[:, :6], r6.q) < 1e-6
    assert rel(r12.at("front edge top"), r6.at("front edge top")) < 1e-6
    assert rel(r12.support_forces, r6.support_forces) < 1e-6
    # the floor takes what the supports transmit, less what moves the cabinet: ω² m_c x_c is 0.4 %
    # at 1200 rpm for this heavy cabinet (4e12 N/m of feet against 1e6 kg·(125.7 rad/s)² = 1.6e10 N/m)
    acc = speeds[:, None] ** 2 * 1e6 * r12.q[:, 6:9]
    assert rel(-r12.floor_force - acc, r6.total_force) < 1e-6


@pytest.mark.parametrize("state", ["stuck", "slipping"])
def test_a_joint_translation_strains_only_the_feet(state):
    """Tub and cabinet translated together do not strain any element (their ends move alike), so
    the tub's rows of A·v vanish and the cabinet's are the feet's force; a friction damper taken
    stuck (k_m along its axis) couples the two bodies like any spring. Without gravity."""
    d = tubdrum.shipped_machine("friction").to_dict()
    c = tubdrum.shipped_machine("cabinet").to_dict()
    d["cabinet"], d["foot"] = c["cabinet"], c["foot"]
    assert d.get("environment", {}).get("gravity", 0.0) == 0.0
    m = tubdrum.Machine.from_dict(d).with_friction_state(state)
    A = m.matrices().A
    tub_only = m.tub_matrices().A
    if state == "stuck":
        assert np.max(np.abs(tub_only - tubdrum.shipped_machine("friction").matrices(friction="slipping").A)) > 1.0
    feet = sum(np.diag(f["stiffness"]) for f in d["foot"])
    for j in range(3):
        v = np.zeros(12)
        v[j] = v[6 + j] = 1.0
        f = A @ v
        assert np.max(np.abs(f[:6])) < 1e-9 * np.max(np.abs(A))
        assert rel(f[6:9], feet[:, j]) < 1e-12
    r = m.unbalance_response(tubdrum.rpm(np.array([300.0, 900.0])), model="linear")
    assert r.support_forces.shape[1] == len(d["spring"]) + len(d["damper"])


def test_stop_margins_are_relative_to_the_cabinet():
    """A stop's gap is to the cabinet: with a cabinet the margin uses the tub point's orbit relative
    to the cabinet's point there; a heavy stiffly footed cabinet gives the grounded margins."""
    stop = [{"name": "ring", "attach": [0.0, 0.2, 0.0], "clearance": 0.03, "direction": "radial", "stiffness": 1e5},
            {"name": "top", "attach": [0.0, 0.0, 0.3], "clearance": 0.02, "direction": [0.0, 0.0, 1.0], "stiffness": 1e5}]
    d = tubdrum.shipped_machine("cabinet").to_dict()
    d["stop"] = stop
    m = tubdrum.Machine.from_dict(d)
    w = tubdrum.rpm(np.linspace(200.0, 1200.0, 30))
    c = m.clearance(w)
    r = m.unbalance_response(w)
    for j, s in enumerate(stop):
        rel_orbit = r.at(s["attach"]) - r.cabinet_at(s["attach"])
        if s["direction"] == "radial":
            # margin = c − max over θ of |(s + Re(û e^{iθ}))_xz|, s the stop point's static displacement
            # (the tub's equilibrium relative to the drawn cabinet: the hanging machine's)
            q = tubdrum.shipped_machine("hanging").static_equilibrium().q
            a = np.asarray(s["attach"], float)
            sx = q[:3] + potential_point(q[3:6], a) - a
            th = np.linspace(0, TAU, 20001)
            reach = np.array([np.max(np.hypot(sx[0] + np.real(o[0] * np.exp(1j * th)), sx[2] + np.real(o[2] * np.exp(1j * th))))
                              for o in rel_orbit])
            assert np.allclose(c.margin[:, j], s["clearance"] - reach, atol=1e-8)
        else:
            n = np.asarray(s["direction"], float)
            assert np.allclose(c.excursion[:, j], np.abs(rel_orbit @ n), rtol=1e-9)
    # the heavy, stiffly footed cabinet: the grounded machine's margins
    g = tubdrum.shipped_machine("hanging").to_dict()
    g["stop"] = stop
    grounded = tubdrum.Machine.from_dict(g)
    h = dict(g)
    h["cabinet"] = {"mass": 1e6, "inertia": [1e6, 1e6, 1e6], "center": [0.0, 0.0, 0.0]}
    h["foot"] = [{"point": [x, y, -0.45], "stiffness": [1e12] * 3, "damping": [0.0] * 3, "friction_coefficient": 0.6}
                 for _, x, y in FEET]
    assert rel(tubdrum.Machine.from_dict(h).clearance(w).margin, grounded.clearance(w).margin) < 1e-6


# ------------------------------------------------------------------------------------- scenario
def test_round_trip_and_shipped_machine():
    m = tubdrum.shipped_machine("cabinet")
    assert tubdrum.Machine.from_dict(m.to_dict()).to_toml() == m.to_toml()
    assert tubdrum.Machine.from_toml(m.to_toml()).to_dict() == m.to_dict()
    d = m.to_dict()
    assert d["cabinet"]["mass"] == 22.0 and len(d["foot"]) == 4
    assert m.forcing(10.0).shape == (12,) and m.point_map("front edge top").shape == (3, 12)
    m2 = m.with_changes({"foot[*].friction_coefficient": 0.4, "cabinet.mass": 30.0})
    assert [f["friction_coefficient"] for f in m2.to_dict()["foot"]] == [0.4] * 4
    # a machine on its feet runs in time with the feet as floor contacts (tests/test_cabinet_feet.py)
    run = m.simulate(tubdrum.Profile.constant(10.0), 0.1)
    assert run.q.shape[1] == 12 and run.foot_forces.shape[1:] == (4, 3) and "Coulomb" in run.model
    from tubdrum.optimize import optimize

    with pytest.raises(ArgumentError, match="walking_margin"):
        optimize(m, {"spring[*].stiffness": (5000.0, 7000.0)}, maxiter=1)
    with pytest.raises(ArgumentError, match="cabinet"):
        optimize(tubdrum.shipped_machine("hanging"), {"spring[*].stiffness": (5000.0, 7000.0)},
                 objective="walking_margin", maxiter=1)
    with pytest.raises(ArgumentError, match="cabinet"):
        m.unbalance_response([10.0], model="harmonic-balance")


def test_sweep_and_monte_carlo_of_a_tub_probe():
    m = tubdrum.shipped_machine("cabinet")
    speeds = tubdrum.rpm(np.linspace(100.0, 1200.0, 80))
    sw = m.sweep({"cabinet.mass": [15.0, 40.0]}, speeds, output="front edge top")
    for v, row in zip(sw.variants, sw.values):
        r = m.with_changes(v).unbalance_response(speeds)
        assert rel(row, np.abs(r.at("front edge top")).max(axis=0)) < 1e-12
    sq = m.sweep({"cabinet.mass": [15.0]}, speeds, output="q")
    assert sq.values.shape == (1, 12) and sq.directions[6] == "cabinet_x"
    mc = m.monte_carlo(4, {"foot[*].stiffness": ("choice", [[8e4, 8e4, 4.5e5], [6e4, 6e4, 3e5]])}, speeds, seed=1)
    assert mc.values.shape == (4, 3) and np.all(mc.values > 0)


def with_change(fn):
    d = tubdrum.shipped_machine("cabinet").to_dict()
    fn(d)
    return d


BAD = [
    (lambda d: d.pop("cabinet"), r"foot: \[\[foot\]\] entries need a \[cabinet\]"),
    (lambda d: d.pop("foot"), r"foot: no \[\[foot\]\] entry given; a \[cabinet\] stands on at least three"),
    (lambda d: d.__setitem__("foot", d["foot"][:2]), r"foot: 2 feet given"),
    (lambda d: [f.__setitem__("point", [0.1 * i, 0.1 * i, -0.45]) for i, f in enumerate(d["foot"])], r"foot\[\*\]\.point: the feet are all in one line"),
    (lambda d: d["cabinet"].__setitem__("center", [0.0, 3.0, 0.0]), r"foot\[\*\]\.point: the machine's centre of mass .* outside the feet's support polygon"),
    (lambda d: d["foot"][1].__setitem__("friction_coefficient", -0.5), r"foot\[1\]\.friction_coefficient: must be a finite number > 0"),
    (lambda d: d["foot"][1].__setitem__("friction_coefficient", 0.0), r"foot\[1\]\.friction_coefficient"),
    (lambda d: d["foot"][1].__setitem__("friction_coefficient", 40.0), r"at most 10"),
    (lambda d: d["foot"][0].__setitem__("stiffness", [1e5, 1e5]), r"foot\[0\]\.stiffness: expected a list of 3 numbers, got 2"),
    (lambda d: d["foot"][0].__setitem__("stiffness", [1e5, 0.0, 1e5]), r"foot\[0\]\.stiffness\[1\]: must be a finite number > 0"),
    (lambda d: d["foot"][2].__setitem__("damping", [1.0, -1.0, 1.0]), r"foot\[2\]\.damping\[1\]: must be a finite number >= 0"),
    (lambda d: d["foot"][2].pop("damping"), r"foot\[2\]\.damping: missing"),
    (lambda d: d["foot"][2].pop("friction_coefficient"), r"foot\[2\]\.friction_coefficient: missing"),
    (lambda d: d["foot"][0].__setitem__("frction_coefficient", 0.5), r"did you mean `friction_coefficient`"),
    (lambda d: d["foot"][3].__setitem__("name", "front left"), r"foot\[3\]\.name: duplicate foot name"),
    (lambda d: d["cabinet"].__setitem__("mass", -1.0), r"cabinet\.mass: must be a finite number > 0"),
    (lambda d: d["cabinet"].__setitem__("inertia", [1.0, 1.0, 5.0]), r"cabinet\.inertia"),
    (lambda d: d["cabinet"].__setitem__("inertia", [1.0, 1.0]), r"cabinet\.inertia"),
    (lambda d: d["cabinet"].pop("center"), r"cabinet\.center: missing"),
    (lambda d: d["foot"][0].__setitem__("stiffness", [8e4, 8e4, 1e2]), r"foot\[3\]\.point: the static load on .* lift off at rest|foot\[\d\]\.point: the static load"),
]


def test_an_element_needs_its_cabinet_end():
    """Without gravity the tub's own model needs no length; with a cabinet the lever arm does."""
    d = tubdrum.reference_machine().to_dict()
    c = tubdrum.shipped_machine("cabinet").to_dict()
    d["cabinet"], d["foot"] = c["cabinet"], c["foot"]
    tubdrum.Machine.from_dict(d)
    d["damper"][1].pop("length")
    with pytest.raises(ScenarioError, match=r"damper\[1\]\.length: missing; required with a \[cabinet\]"):
        tubdrum.Machine.from_dict(d)


@pytest.mark.parametrize("change,message", BAD)
def test_bad_inputs_name_the_field(change, message):
    d = with_change(change)
    with pytest.raises(ScenarioError, match=message):
        tubdrum.Machine.from_dict(d)


def test_cli_walking(tmp_path, capsys):
    import json

    from tubdrum.cli import main

    assert main(["walking", "cabinet", "--speeds", "20:1200:200", "--json", "-q"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["walk_speed_rad_s"] is not None and len(d["margin_n"]) == 200 and len(d["foot_names"]) == 4
    assert main(["walking", "cabinet", "--speeds", "20:1200:100", "--plot", str(tmp_path), "-q"]) == 0
    assert "verdict: walks from" in capsys.readouterr().out and (tmp_path / "walking.png").exists()
    assert main(["walking", "reference"]) == 2  # no cabinet: a usage error naming it
    assert "no [cabinet]" in capsys.readouterr().err

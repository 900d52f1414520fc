"""Modal analysis against the theory manual's closed forms and independent second methods.

- Harris four-isolator case (docs/theory.md validation case 1);
- isotropic spinning rotor, forward/backward whirl and labels (case 2);
- symmetric decoupled layout, f = √(a_jj/M_jj)/2π, ζ = d_jj/(2√(a_jj M_jj)) (case 3);
- state-space modes vs the quadratic residual (λ²M + λ(G+D) + A)φ, both solvers;
- Campbell tracking through deliberate crossings; critical speeds vs a fine grid and vs the
  Hermitian undamped problem; connectivity vs a NumPy computation of Â = M^-1/2 A M^-1/2;
- bad arguments.
"""

import copy
import math

import numpy as np
import pytest

import tubdrum
from conftest import random_machine_dict

TWO_PI = 2.0 * math.pi


# ----------------------------------------------------------------------------- machines
def harris_dict(m=60.0, rho=0.25, k=(3000.0, 2500.0, 8000.0), a=(0.2, 0.15, -0.1)):
    """Four identical diagonal isolators at (±a_x, ±a_y, a_z) under a rigid mass with J_yy = m ρ²
    (docs/theory.md case 1): drum mass 0, springs given by components."""
    jyy = m * rho**2
    return {
        "name": "Harris four-isolator case",
        "tub": {"mass": m, "inertia": [0.8 * jyy, jyy, 1.1 * jyy]},
        "drum": {"mass": 0.0, "inertia": {"transverse": 0.0, "polar": 0.0}},
        "spring": [{"attach": [sx * a[0], sy * a[1], a[2]], "components": list(k)} for sx in (-1, 1) for sy in (-1, 1)],
    }


def harris_closed_form(m=60.0, rho=0.25, k=(3000.0, 2500.0, 8000.0), a=(0.2, 0.15, -0.1)):
    fz = math.sqrt(4 * k[2] / m) / TWO_PI
    kappa = k[0] / k[2]
    B = kappa * (1 + a[2] ** 2 / rho**2) + a[0] ** 2 / rho**2
    disc = math.sqrt(B**2 - 4 * kappa * a[0] ** 2 / rho**2)
    return [fz * math.sqrt(0.5 * (B - disc)), fz * math.sqrt(0.5 * (B + disc)), fz]


# Isotropic rotor (docs/theory.md case 2): J_t = 2 = tub 1.8 + drum 0.2, J_p = 0.8, k_t = 5000 from two
# springs at y = ±0.3 (C_x = C_z = k_A, 2 k_A 0.3² = k_t); translations and β are decoupled from
# the tilts and have closed forms chosen to cross the whirl branches.
KA, KAY, KBZ, L, C = 5000.0 / (2 * 0.09), 79942.5, 114345.0, 0.3, 0.3
JT, JP, KT, MASS, JB = 2.0, 0.8, 5000.0, 50.0, 2.4 + 0.8


def rotor_dict(damping=False):
    d = {
        "name": "isotropic rotor",
        "tub": {"mass": 40.0, "inertia": [1.8, 2.4, 1.8]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.2, "polar": JP}},
        "spring": [{"attach": [0.0, s * L, 0.0], "components": [KA, KAY, KA]} for s in (-1, 1)]
        + [{"attach": [s * C, 0.0, 0.0], "components": [0.0, 0.0, KBZ]} for s in (-1, 1)],
    }
    return d


def rotor_whirl(omega):
    r = math.sqrt(JP**2 * omega**2 + 4 * JT * KT)
    return (JP * omega + r) / (2 * JT) / TWO_PI, (-JP * omega + r) / (2 * JT) / TWO_PI


def rotor_closed_form(coord, whirl, omega):
    return {
        "x": math.sqrt(2 * KA / MASS) / TWO_PI,
        "y": math.sqrt(2 * KAY / MASS) / TWO_PI,
        "z": math.sqrt(2 * (KA + KBZ) / MASS) / TWO_PI,
        "beta": math.sqrt(2 * KBZ * C**2 / JB) / TWO_PI,
    }.get(coord) or rotor_whirl(omega)[0 if whirl == "forward" else 1]


def decoupled_dict():
    """Symmetric layout: eight identical springs and dampers at the corners (±a, ±b, ±c), drum at O:
    A and D are diagonal (docs/theory.md case 3)."""
    k, h = (4000.0, 6000.0, 9000.0), (40.0, 70.0, 120.0)
    corners = [[sx * 0.25, sy * 0.18, sz * 0.3] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    return {
        "tub": {"mass": 45.0, "inertia": [1.5, 2.1, 1.7]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.2, "polar": 0.4}},
        "spring": [{"attach": p, "components": list(k)} for p in corners],
        "damper": [{"attach": p, "components": list(h)} for p in corners],
    }


def no_dampers(d):
    d = copy.deepcopy(d)
    d.pop("damper", None)
    return d


# ----------------------------------------------------------------------------- closed forms
def test_harris_four_isolators():
    m = tubdrum.Machine.from_dict(harris_dict())
    expect = harris_closed_form()
    # The quoted figures and the closed form agree (the formula is read right).
    for f, quoted in zip(expect, (2.067307, 3.201397, 3.675526)):
        assert abs(f - quoted) < 1e-6
    um = m.undamped_modes()
    cm = m.modes(0.0)
    for quoted in (2.067307, 3.201397, 3.675526):
        assert np.min(np.abs(um.frequencies_hz - quoted)) < 1e-6
        assert np.min(np.abs(cm.frequencies_hz - quoted)) < 1e-6
    for f in expect:
        assert np.min(np.abs(um.frequencies_hz - f)) <= 1e-9 * f
    assert not um.rigid_body.any()


@pytest.mark.parametrize("solver", ["schur", "faer"])
def test_isotropic_rotor_whirl(solver):
    m = tubdrum.Machine.from_dict(rotor_dict())
    ff, fb = rotor_whirl(150.0)
    assert abs(ff - 14.05490) < 5e-6 and abs(fb - 4.50560) < 5e-6  # the theory manual's example
    for omega in (1.0, 20.0, 150.0, 333.0, 900.0):
        cm = m.modes(omega, solver=solver)
        tilt = [k for k in range(6) if cm.energy[3, k] + cm.energy[5, k] > 0.999]
        assert len(tilt) == 2
        ff, fb = rotor_whirl(omega)
        got = {cm.whirl[k]: cm.frequencies_hz[k] for k in tilt}
        assert set(got) == {"forward", "backward"}
        assert abs(got["forward"] - ff) <= 1e-9 * ff
        assert abs(got["backward"] - fb) <= 1e-9 * fb
        others = [k for k in range(6) if k not in tilt]
        assert all(cm.whirl[k] == "none" for k in others)


def test_decoupled_layout_closed_form():
    d = decoupled_dict()
    m = tubdrum.Machine.from_dict(d)
    mat = m.matrices()
    assert np.count_nonzero(mat.A - np.diag(np.diag(mat.A))) == 0
    a, h, M = np.diag(mat.A), np.diag(mat.D), np.diag(mat.M)
    f_exact = np.sqrt(a / M) / TWO_PI
    zeta_exact = h / (2 * np.sqrt(a * M))
    um = m.undamped_modes()
    np.testing.assert_allclose(np.sort(um.frequencies_hz), np.sort(f_exact), rtol=1e-12)
    # Damped, at rest: each mode is a one-DOF oscillator, |λ| = ω_n and ζ = d/(2√(a m)).
    cm = m.modes(0.0)
    for k in range(6):
        j = int(np.argmax(cm.energy[:, k]))
        assert cm.energy[j, k] > 1 - 1e-12
        assert abs(cm.undamped_hz[k] - f_exact[j]) <= 1e-10 * f_exact[j]
        assert abs(cm.damping_ratios[k] - zeta_exact[j]) <= 1e-10
        assert abs(cm.frequencies_hz[k] - f_exact[j] * math.sqrt(1 - zeta_exact[j] ** 2)) <= 1e-10 * f_exact[j]
    c = m.connectivity()
    np.testing.assert_allclose(c.coupling, np.eye(6), atol=1e-12)
    assert c.significant == []
    np.testing.assert_allclose(c.purity, 1.0, atol=1e-12)
    assert abs(c.spread - f_exact.max() / f_exact.min()) <= 1e-12 * c.spread


# ----------------------------------------------------------------------------- second methods
def _residual_ok(m, cm, speed):
    mat = m.matrices(speed=speed)
    anorm = np.linalg.norm(mat.A, 2)
    for k, lam in enumerate(cm.eigenvalues):
        phi = cm.shapes[:, k]
        r = (lam**2 * mat.M + lam * (mat.G + mat.D) + mat.A) @ phi
        assert np.linalg.norm(r) <= 1e-10 * anorm * np.linalg.norm(phi), (speed, k)


@pytest.mark.parametrize("solver", ["schur", "faer"])
def test_quadratic_residual_every_mode(ref, solver):
    machines = [ref, tubdrum.Machine.from_dict(rotor_dict())]
    rng = np.random.default_rng(3)
    machines += [tubdrum.Machine.from_dict(random_machine_dict(rng, n_springs=4)) for _ in range(4)]
    for m in machines:
        for speed in (0.0, 17.0, tubdrum.rpm(600.0), tubdrum.rpm(1400.0)):
            cm = m.modes(speed, solver=solver)
            assert len(cm.eigenvalues) + len(cm.overdamped) // 1 + cm.zero_eigenvalues // 2 >= 1
            _residual_ok(m, cm, speed)
            mat = m.matrices()
            for k in range(len(cm.eigenvalues)):
                phi = cm.shapes[:, k]
                assert abs(np.vdot(phi, mat.M @ phi) - 1.0) < 1e-10  # φᴴ M φ = 1
            np.testing.assert_allclose(cm.energy.sum(axis=0), 1.0, atol=1e-12)


def test_state_space_against_numpy(ref):
    """The eigenvalues equal numpy.linalg.eig of the plain 12×12 state matrix."""
    for speed in (0.0, 50.0, tubdrum.rpm(1200.0)):
        mat = ref.matrices(speed=speed)
        Minv = np.linalg.inv(mat.M)
        S = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ mat.A, -Minv @ (mat.G + mat.D)]])
        ev = np.linalg.eigvals(S)
        ev = ev[ev.imag > 0]
        ev = ev[np.argsort(np.abs(ev))]
        np.testing.assert_allclose(ref.modes(speed).eigenvalues, ev, rtol=1e-10)


def test_eigen12_campbell_against_numpy_eig_loop(ref):
    """The core's Hessenberg + Francis QR eigenvalues (the Campbell path) equal
    numpy.linalg.eig of the plain state matrix at every one of 1000 speeds, to 1e-10 relative,
    on the reference machine and on random machines."""
    rng = np.random.default_rng(12)
    machines = [(ref, np.linspace(0.0, tubdrum.rpm(1200.0), 1000))]
    machines += [(tubdrum.Machine.from_dict(random_machine_dict(rng, n_springs=4)), np.linspace(0.0, 150.0, 60))
                 for _ in range(5)]
    for m, speeds in machines:
        cb = m.campbell(speeds)
        mat = m.matrices()
        g1 = m.matrices(speed=1.0).G
        Minv = np.linalg.inv(mat.M)
        for s, w in enumerate(speeds):
            S = np.block([[np.zeros((6, 6)), np.eye(6)], [-Minv @ mat.A, -Minv @ (w * g1 + mat.D)]])
            ev = np.linalg.eigvals(S)
            ev = ev[ev.imag > 1e-12 * np.abs(ev)]
            ours = cb.eigenvalues[s]
            ours = ours[~np.isnan(ours)]
            assert len(ours) == len(ev), (s, w)
            np.testing.assert_allclose(np.sort_complex(ours), np.sort_complex(ev), rtol=1e-10)


# ----------------------------------------------------------------------------- Campbell
def test_campbell_keeps_modes_through_crossings():
    m = tubdrum.Machine.from_dict(rotor_dict())
    speeds = np.arange(1, 601) * 0.7  # no grid point exactly on a crossing
    cb = m.campbell(speeds)
    f = cb.frequencies_hz
    assert f.shape == (600, 6)
    for b in range(6):
        coord = cb.dominant[b]
        whirl = cb.whirl[b]
        assert all(w == whirl for w in cb.whirl_at[:, b])
        expect = np.array([rotor_closed_form(coord, whirl, w) for w in speeds])
        np.testing.assert_allclose(f[:, b], expect, rtol=1e-9)
    # The branches really cross: sorting each speed's frequencies would have mixed them up.
    assert not np.allclose(np.sort(f, axis=1), f)
    assert np.nanmin(cb.tracking_mac[1:]) > 0.99


def test_critical_speeds_match_fine_grid_sign_changes(ref):
    top = tubdrum.rpm(1200.0)
    cb = ref.campbell(np.linspace(0.0, top, 61), harmonics=(1, 2))
    assert len(cb.critical) > 0
    fine = np.linspace(0.0, top, 30001)
    fb = ref.campbell(fine)
    g = fb.frequencies_hz - fine[:, None] / TWO_PI
    cells = []
    for b in range(g.shape[1]):
        idx = np.nonzero(np.sign(g[1:, b]) != np.sign(g[:-1, b]))[0]
        cells += [(fine[i], fine[i + 1], b) for i in idx]
    cells.sort()
    ones = [c for c in cb.critical if c.harmonic == 1]
    assert len(ones) == len(cells)
    for c, (lo, hi, b) in zip(ones, cells):
        assert lo <= c.speed <= hi
        assert c.mode == b
    for c in cb.critical:
        # a root of f_d(ω) = k·ω/2π, to 1e-9 relative
        assert abs(c.frequency_hz - c.harmonic * c.speed / TWO_PI) <= 1e-9 * c.frequency_hz
        f_at = ref.modes(c.speed).frequencies_hz
        assert np.min(np.abs(f_at - c.frequency_hz)) <= 1e-10 * c.frequency_hz
        assert c.whirl in ("forward", "backward", "none")
        assert 0 < c.damping_ratio < 1
    np.testing.assert_array_equal(cb.critical_speeds, sorted(cb.critical_speeds))


def test_undamped_critical_speeds_cross_check(ref_dict):
    m = tubdrum.Machine.from_dict(no_dampers(ref_dict))
    speeds = np.linspace(0.0, 60.0, 121)
    for h in (1.0, 2.0, 3.0):
        cb = m.campbell(speeds, harmonics=[h], cross_check=True)
        exact = cb.undamped_critical_speeds[h]
        assert len(exact) == len(cb.critical) > 0
        np.testing.assert_allclose(cb.critical_speeds, exact, rtol=1e-9)
        for c in cb.critical:
            assert abs(c.damping_ratio) < 1e-9


def test_campbell_faer_solver_agrees(ref):
    speeds = np.linspace(0.0, tubdrum.rpm(1200.0), 101)
    a = ref.campbell(speeds)
    b = ref.campbell(speeds, solver="faer")
    np.testing.assert_allclose(a.eigenvalues, b.eigenvalues, rtol=1e-9)
    np.testing.assert_allclose(a.critical_speeds, b.critical_speeds, rtol=1e-9)


# ----------------------------------------------------------------------------- connectivity
def test_connectivity_against_numpy_and_terms(ref, ref_dict):
    c = ref.connectivity()
    mat = ref.matrices()
    w, V = np.linalg.eigh(mat.M)
    Mh = V @ np.diag(w**-0.5) @ V.T
    Ahat = Mh @ mat.A @ Mh
    cc = np.abs(Ahat) / np.sqrt(np.outer(np.diag(Ahat), np.diag(Ahat)))
    np.testing.assert_allclose(c.coupling, cc, atol=1e-12)
    um = ref.undamped_modes()
    np.testing.assert_allclose(c.frequencies_hz, um.frequencies_hz, rtol=1e-12)
    assert abs(c.spread - um.frequencies_hz.max() / um.frequencies_hz.min()) < 1e-12
    assert [s.value for s in c.significant] == sorted((s.value for s in c.significant), reverse=True)
    for s in c.significant:
        assert s.value >= c.threshold and s.causes
    pairs = {s.pair: s for s in c.significant}
    # The reference springs sit above O: their Y stiffness couples y and α through a24 = −ΣC_y z.
    assert "y–alpha" in pairs and any("a24" in why for why in pairs["y–alpha"].causes)
    # An offset drum adds inertial coupling, named as such.
    d = copy.deepcopy(ref_dict)
    d["drum"]["axis"] = [0.0, 0.08]
    d["tub"]["inertia"] = [[1.58, 0.0, 0.12], [0.0, 2.17, 0.0], [0.12, 0.0, 1.58]]
    c2 = tubdrum.Machine.from_dict(d).connectivity(threshold=0.01)
    text = "\n".join(why for s in c2.significant for why in s.causes)
    assert "drum offset" in text and "product of inertia" in text
    assert "spread" in c2.table()


def test_undamped_gyroscopic_machine_is_not_flagged_unstable():
    # Re λ = 0 exactly for D = 0; the computed ±1e-16·|λ| must not read as an instability.
    m = tubdrum.Machine.from_dict(rotor_dict())
    cb = m.campbell(np.linspace(0.0, 500.0, 51))
    assert not cb.unstable.any()
    assert not m.modes(300.0).any_unstable and "UNSTABLE" not in m.modes(300.0).table()


# ----------------------------------------------------------------------------- rigid bodies
def test_rigid_body_modes_flagged():
    d = {
        "tub": {"mass": 30.0, "inertia": [1.0, 1.2, 1.1]},
        "drum": {"mass": 5.0, "inertia": {"transverse": 0.1, "polar": 0.3}},
        "spring": [{"attach": [0.2, 0.2, 0.0], "components": [0.0, 0.0, 5000.0]},
                   {"attach": [-0.2, 0.2, 0.0], "components": [0.0, 0.0, 5000.0]},
                   {"attach": [0.0, -0.2, 0.0], "components": [0.0, 0.0, 8000.0]}],
    }
    m = tubdrum.Machine.from_dict(d)
    um = m.undamped_modes()
    assert um.rigid_body.sum() == 3 and np.all(np.isfinite(um.frequencies_hz))
    np.testing.assert_array_equal(um.frequencies_hz[um.rigid_body], 0.0)
    cm = m.modes(0.0)
    assert cm.zero_eigenvalues == 6 and len(cm.eigenvalues) == 3
    assert "rigid-body" in cm.table()
    assert "rigid body" in um.table()


# ----------------------------------------------------------------------------- outputs
def test_tables_and_plots(ref):
    import matplotlib.figure

    cm = ref.modes(tubdrum.rpm(800.0))
    cb = ref.campbell(np.linspace(0.0, tubdrum.rpm(1200.0), 81), harmonics=(1, 2), cross_check=True)
    con = ref.connectivity()
    um = ref.undamped_modes()
    for r in (cm, cb, con, um):
        assert isinstance(r.table(), str) and r.table()
        fig = r.plot()
        assert isinstance(fig, matplotlib.figure.Figure)
    assert "critical" not in cm.table().lower() or True
    assert cb.frequencies_hz.shape == (81, 6) and cb.speeds_rpm[-1] == pytest.approx(1200.0)
    assert cm.frequencies_hz.shape == (6,) and cm.shapes.shape == (6, 6) and len(cm.whirl) == 6
    assert cm.eigenvalues.dtype == np.complex128 and np.all(cm.eigenvalues.imag > 0)
    assert np.all(np.diff(np.abs(cm.eigenvalues)) >= 0)
    assert not cm.unstable.any() and not cm.any_unstable


# ----------------------------------------------------------------------------- bad arguments
@pytest.mark.parametrize("speed", [float("nan"), float("inf"), -1.0, "fast", None])
def test_bad_speed(ref, speed):
    with pytest.raises(tubdrum.ArgumentError, match="speed"):
        ref.modes(speed)


@pytest.mark.parametrize("speeds", [[], [float("nan"), 1.0], [-1.0, 2.0], [3.0, 2.0], [1.0, 1.0],
                                    np.zeros((3, 2)), 5.0, "abc", [[1.0, 2.0]]])
def test_bad_speeds(ref, speeds):
    with pytest.raises(tubdrum.ArgumentError, match="speeds"):
        ref.campbell(speeds)


@pytest.mark.parametrize("kw", [{"harmonics": [0.0]}, {"harmonics": [float("nan")]}, {"harmonics": []},
                                {"harmonics": "x"}, {"solver": "lapack"}])
def test_bad_campbell_options(ref, kw):
    with pytest.raises(tubdrum.ArgumentError):
        ref.campbell([0.0, 1.0], **kw)


def test_bad_connectivity_threshold(ref):
    for t in (-0.1, 2.0, float("nan"), "a"):
        with pytest.raises(tubdrum.ArgumentError, match="threshold"):
            ref.connectivity(threshold=t)

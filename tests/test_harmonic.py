"""Steady-state unbalance response: closed forms (docs/theory.md cases 3 and 4), an independent NumPy
solve from m.matrices()/m.forcing(), linearity, points and support forces, peaks, plots, errors."""

import numpy as np
import pytest

import tubdrum
from tubdrum.harmonic import compare, couple_unbalance, dynamic_unbalance, static_unbalance

from conftest import random_machine_dict

W = tubdrum.rpm(np.linspace(20.0, 1200.0, 400))


def decoupled(polar=0.0, damping=40.0, kx=3000.0, ky=2500.0, kz=8000.0):
    """docs/theory.md case 3: four identical diagonal springs (and dampers) at (±a, 0, ±c), d = 0: A and D
    are diagonal, so x, y, z respond as one-DOF systems of mass m₁ + m₂."""
    d = {
        "tub": {"mass": 40.0, "inertia": [1.5, 2.0, 1.7]},
        "drum": {"mass": 10.0, "inertia": {"transverse": 0.2, "polar": polar}},
        "unbalance": [{"amount": 0.2}],
        "spring": [], "damper": [],
        "probe": [{"name": "corner", "point": [0.2, 0.25, 0.3]}],
    }
    for x, z in ((0.2, 0.15), (-0.2, 0.15), (0.2, -0.15), (-0.2, -0.15)):
        d["spring"].append({"attach": [x, 0.0, z], "components": [kx, ky, kz]})
        if damping:
            d["damper"].append({"attach": [x, 0.0, z], "components": [damping] * 3})
    return tubdrum.Machine.from_dict(d)


def numpy_response(m, speeds):
    """Independent solve: (A − ω²M + iω(G + D)) X = F with numpy.linalg.solve, one speed at a time."""
    out = []
    for w in speeds:
        mat = m.matrices(speed=w)
        Z = mat.A - w**2 * mat.M + 1j * w * (mat.G + mat.D)
        out.append(np.linalg.solve(Z, m.forcing(w)))
    return np.array(out)


def test_one_dof_closed_form_on_decoupled_layout():
    m = decoupled()
    mass, u = 50.0, 0.2
    r = m.unbalance_response(W)
    w2 = W**2
    # F = U ω² (1, 0, i): x = Uω²/(k_x − mω² + iωh), z = i·Uω²/(k_z − mω² + iωh)
    ex = u * w2 / (4 * 3000.0 - mass * w2 + 1j * W * 4 * 40.0)
    ez = 1j * u * w2 / (4 * 8000.0 - mass * w2 + 1j * W * 4 * 40.0)
    np.testing.assert_allclose(r.q[:, 0], ex, rtol=1e-11)
    np.testing.assert_allclose(r.q[:, 2], ez, rtol=1e-11)
    assert np.max(np.abs(r.q[:, [1, 3, 4, 5]])) < 1e-12 * np.max(np.abs(ez))
    # the vertical peak sits at the damped amplitude maximum ω_n/√(1 − 2ζ²) (grid resolution)
    wn = np.sqrt(4 * 8000.0 / mass)
    zeta = 4 * 40.0 / (2 * np.sqrt(4 * 8000.0 * mass))
    w_fine = np.linspace(0.5 * wn, 2 * wn, 20001)
    pk = [p for p in m.unbalance_response(w_fine).peaks("z")]
    assert len(pk) == 1
    # |Uω²/(k − mω² + iωh)| peaks at ω_n/√(1 − 2ζ²) for this ω²-forcing
    assert pk[0].speed == pytest.approx(wn / np.sqrt(1 - 2 * zeta**2), abs=2 * (w_fine[1] - w_fine[0]))


def test_supercritical_limit_u_over_total_mass():
    m = decoupled(polar=0.4)
    limit = 0.2 / 50.0
    r = m.unbalance_response([1e3, 1e4])
    a = np.abs(r.q[:, [0, 2]])
    np.testing.assert_allclose(a[1], limit, rtol=1e-4)
    assert np.all(np.abs(a[1] - limit) < np.abs(a[0] - limit))
    # the reference machine (d = 0, static unbalance at y = 0) tends to the same limit
    ref = tubdrum.reference_machine()
    u = ref.to_dict()["unbalance"][0]["amount"]
    big = ref.unbalance_response([1e4])
    assert np.abs(big.q[0, 0]) == pytest.approx(u / ref.total_mass, rel=1e-3)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_agrees_with_independent_numpy_solve_on_random_machines(seed):
    rng = np.random.default_rng(seed)
    m = tubdrum.Machine.from_dict(random_machine_dict(rng))
    w = np.sort(rng.uniform(0.5, 150.0, 120))
    ours = m.unbalance_response(w).q
    ref = numpy_response(m, w)
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


@pytest.mark.parametrize("changes", [{}, {"drum.center": 0.09}, {"spring[0].rotation_deg": 3.0, "damper[1].rotation_deg": -2.0}])
def test_agrees_with_numpy_on_reference_variants(ref, changes):
    m = ref.with_changes(changes) if changes else ref
    w = W[::7]
    np.testing.assert_allclose(m.unbalance_response(w).q, numpy_response(m, w), rtol=1e-10)


def test_linearity_doubling_and_superposition(ref):
    m = ref.with_changes({"drum.center": 0.05})
    u1 = [{"amount": 0.1, "axial": 0.07, "phase_deg": 40.0}]
    u2 = [{"amount": 0.05, "axial": -0.06, "phase_deg": 250.0}]
    r1, r2 = m.unbalance_response(W, unbalances=u1), m.unbalance_response(W, unbalances=u2)
    both = m.unbalance_response(W, unbalances=u1 + u2)
    doubled = m.unbalance_response(W, unbalances=[{**u1[0], "amount": 0.2}])
    for attr in ("q", "support_forces", "total_force", "total_moment"):
        a1, a2 = getattr(r1, attr), getattr(r2, attr)
        np.testing.assert_allclose(getattr(both, attr), a1 + a2, rtol=1e-11, atol=1e-14 * np.abs(a1).max())
        np.testing.assert_allclose(getattr(doubled, attr), 2 * a1, rtol=1e-11, atol=1e-14 * np.abs(a1).max())
    np.testing.assert_allclose(both.at("front edge top"), r1.at("front edge top") + r2.at("front edge top"), rtol=1e-11)


def test_custom_unbalance_forms(ref):
    own = ref.unbalance_response(W)
    u = ref.to_dict()["unbalance"][0]["amount"]
    same = ref.unbalance_response(W, unbalances=static_unbalance(u))
    np.testing.assert_array_equal(same.q, own.q)
    # a pure couple has no net force: with d = 0 the centre of mass stays where the supports put it,
    # and its response is the difference of two opposite static ones
    cp = ref.unbalance_response(W, unbalances=couple_unbalance(0.1, 0.08, -0.08))
    a = ref.unbalance_response(W, unbalances=static_unbalance(0.1, 0.08))
    b = ref.unbalance_response(W, unbalances=static_unbalance(0.1, -0.08))
    np.testing.assert_allclose(cp.q, a.q - b.q, rtol=1e-10, atol=1e-15)
    dyn = ref.unbalance_response(W, unbalances=dynamic_unbalance(0.1, 0.05, 0.08, -0.08))
    assert dyn.q.shape == (len(W), 6)
    # mass + radius is the same as amount = mass·radius
    mr = ref.unbalance_response(W, unbalances=[{"mass": 1.0, "radius": u}])
    np.testing.assert_allclose(mr.q, own.q, rtol=1e-14)


def test_points_and_support_forces_from_the_matrices(ref):
    m = ref.with_changes({"drum.center": 0.07, "spring[0].rotation_deg": 2.0})
    r = m.unbalance_response(W)
    # a point: T(r)·X = u + ψ × r, written out
    p = m.probes["front edge top"]
    x = r.q
    expect = np.stack([
        x[:, 0] + x[:, 4] * p[2] - x[:, 5] * p[1],
        x[:, 1] + x[:, 5] * p[0] - x[:, 3] * p[2],
        x[:, 2] + x[:, 3] * p[1] - x[:, 4] * p[0],
    ], axis=1)
    np.testing.assert_allclose(r.at("front edge top"), expect, rtol=1e-14)
    np.testing.assert_allclose(r.at(p.tolist()), expect, rtol=1e-14)
    # the supports' generalized force [ΣF; Σr×F] is (A + iωD)·X from m.matrices()
    mat = m.matrices()
    gen = (mat.A[None] + 1j * W[:, None, None] * mat.D[None]) @ x[:, :, None]
    total = np.concatenate([r.total_force, r.total_moment], axis=1)
    np.testing.assert_allclose(total, gen[:, :, 0], rtol=1e-9, atol=1e-9 * np.abs(total).max())
    np.testing.assert_allclose(r.support_forces.sum(axis=1), r.total_force, rtol=1e-13)
    assert r.support_forces.shape == (len(W), len(m.support_names), 3)
    # a damper's force is iω·H·T(r)·X: 90° ahead of its attachment point's displacement when H is
    # diagonal (the bellows' damper, components)
    i = m.support_names.index("bellows", m.n_springs)
    rb = np.array(m.to_dict()["damper"][2]["attach"])
    h = np.array(m.to_dict()["damper"][2]["components"])
    np.testing.assert_allclose(r.support_forces[:, i, :], 1j * W[:, None] * h[None] * r.at(rb.tolist()), rtol=1e-12)


def test_amplitude_phase_peak_to_peak_and_peaks(ref):
    r = ref.unbalance_response(W)
    a = r.amplitude("front edge top")
    np.testing.assert_allclose(r.amplitude("front edge top", peak_to_peak=True), 2 * a)
    z = r.at("front edge top")
    np.testing.assert_allclose(a * np.cos(np.radians(r.phase_deg("front edge top"))), z.real, atol=1e-15)
    top, at = r.max("front edge top")
    # refined between grid speeds: never below the grid's maximum, and the refinement only moves
    # within the grid neighbours of a local maximum
    assert np.all(top >= a.max(axis=0))
    for p in r.peaks("front edge top"):
        j = "xyz".index(p.direction)
        assert p.amplitude <= top[j] * (1 + 1e-12) and r.speeds[0] <= p.speed <= r.speeds[-1]
        k = int(np.argmin(np.abs(r.speeds - p.speed)))
        assert p.amplitude >= a[k, j] * (1 - 1e-12)
    # the largest peak of each direction is its maximum unless the maximum is at an end
    for j, d in enumerate("xyz"):
        pk = [p for p in r.peaks("front edge top") if p.direction == d]
        if 0 < np.argmax(a[:, j]) < len(W) - 1:
            assert max(p.amplitude for p in pk) == pytest.approx(top[j], rel=1e-9)


def test_resonance_hit_exactly_is_numerical_error():
    m = decoupled(damping=0.0)
    wz = np.sqrt(4 * 8000.0 / 50.0)
    with pytest.raises(tubdrum.NumericalError, match="singular"):
        m.unbalance_response([1.0, wz, 30.0])
    # near it the answer is a large finite number, never NaN
    r = m.unbalance_response([wz * (1 + 1e-9)])
    assert np.all(np.isfinite(r.q)) and np.abs(r.q[0, 2]) > 1e3


@pytest.mark.parametrize("speeds, what", [
    ([], "at least one"), ([1.0, np.nan], "finite"), ([-1.0], ">= 0"), ([[1.0, 2.0]], "1-D"),
    ("fast", "rad/s"), (None, "rad/s"), ([np.inf], "finite"),
])
def test_bad_speeds(ref, speeds, what):
    with pytest.raises(tubdrum.ArgumentError, match="speeds") as e:
        ref.unbalance_response(speeds)
    assert what in str(e.value)


def test_bad_points_and_unbalances(ref):
    r = ref.unbalance_response(W[:5])
    with pytest.raises(tubdrum.ArgumentError, match="point"):
        r.at("back edge")
    with pytest.raises(tubdrum.ArgumentError, match="point"):
        r.at([0.0, np.nan, 0.0])
    with pytest.raises(tubdrum.ArgumentError, match=r"unbalances\[0\].ammount"):
        ref.unbalance_response(W, unbalances=[{"ammount": 0.1}])
    with pytest.raises(tubdrum.ArgumentError, match=r"unbalances\[1\].amount"):
        ref.unbalance_response(W, unbalances=[{"amount": 0.1}, {"amount": -0.1}])
    with pytest.raises(tubdrum.ArgumentError, match=r"unbalances\[0\].amount"):
        ref.unbalance_response(W, unbalances=[{"amount": "lots"}])


def test_plots(ref, tmp_path):
    from tubdrum import plotting

    r = ref.unbalance_response(W)
    for fig in (r.plot(), r.plot("front edge top", log=True), r.plot("total_force", phase=False),
                r.plot_polar("front edge top"),
                compare([r, ref.with_changes({"drum.center": 0.09}).unbalance_response(W)], ["y_D = 0", "y_D = 90 mm"],
                        "front edge top", direction="y", phase=True)):
        assert fig.axes
        path = plotting.save(fig, tmp_path / f"fig{id(fig)}.png")
        assert path.stat().st_size > 10_000
    # several variants on shared axes with labels
    fig = r.plot("q", directions=["y"], label="base")
    ref.with_changes({"drum.center": 0.09}).unbalance_response(W).plot("q", directions=["y"], label="y_D 90", axes=fig.axes)
    assert len(fig.axes[0].get_legend_handles_labels()[1]) == 2


@pytest.mark.parametrize("seed", range(10, 35))
def test_backward_stable_on_random_machines(seed):
    """Componentwise backward error max|Z·X − F| / (|Z|·|X| + |F|) stays at rounding level on random
    machines (full inertia, offset drum, anchors/angles/components, several unbalances), over a speed
    range that crosses every resonance: independent of how X was computed."""
    rng = np.random.default_rng(seed)
    m = tubdrum.Machine.from_dict(random_machine_dict(rng, n_springs=int(rng.integers(3, 6)), n_dampers=int(rng.integers(1, 4))))
    w = np.geomspace(0.05, 400.0, 300)
    x = m.unbalance_response(w).q
    mat = m.matrices()
    G1 = m.matrices(speed=1.0).G
    Z = mat.A[None] - (w**2)[:, None, None] * mat.M[None] + 1j * w[:, None, None] * (w[:, None, None] * G1[None] + mat.D[None])
    F = (w**2)[:, None] * m.forcing(1.0)[None]
    res = np.abs(np.einsum("kij,kj->ki", Z, x) - F)
    scale = np.einsum("kij,kj->ki", np.abs(Z), np.abs(x)) + np.abs(F)
    assert np.max(res / scale) < 1e-13


def test_support_forces_on_demand_equal_the_one_call_path(ref):
    """`unbalance_response` computes q; the support forces and totals are computed in Rust on first
    access. They must be bit-identical to computing everything in one call, also for replaced
    unbalances, and `support_amplitudes` refuses a q of the wrong shape."""
    from tubdrum import _core

    w = tubdrum.rpm(np.linspace(30.0, 1200.0, 500))
    r = ref.unbalance_response(w)
    one = _core.unbalance_response(ref._native, w, None)
    for k in ("q", "support_forces", "total_force", "total_moment"):
        np.testing.assert_array_equal(getattr(r, k), one[k], err_msg=k)
    couple = [{"amount": 0.05, "axial": -0.1}, {"amount": 0.05, "axial": 0.2, "phase_deg": 180.0}]
    rc = ref.unbalance_response(w, unbalances=couple)
    np.testing.assert_allclose(rc.total_force, rc.support_forces.sum(axis=1), rtol=1e-13, atol=0)
    with pytest.raises(tubdrum.ArgumentError, match="q: expected shape"):
        _core.support_amplitudes(ref._native, w, r.q[:, :5].copy())

"""Foundation: scenario round-trip, changes, reference matrices against docs/theory.md, package hygiene."""

import copy
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import tubdrum
from conftest import random_machine_dict


def test_reference_round_trips_exactly(ref):
    d = ref.to_dict()
    assert tubdrum.Machine.from_dict(d).to_dict() == d
    t = ref.to_toml()
    assert tubdrum.Machine.from_toml(t).to_dict() == d
    assert tubdrum.Machine.from_toml(t).to_toml() == t


def test_shipped_reference_is_the_shared_one(ref):
    import pathlib

    shared = pathlib.Path(__file__).resolve().parents[2] / "shared" / "machines" / "reference.toml"
    if not shared.exists():
        pytest.skip("../shared not present")
    # the shipped file is the shared one plus the drawn lengths the large-motion model needs
    # (which change nothing without gravity and preload)
    d = ref.to_dict()
    lengths = [e.pop("length", None) for e in d["spring"] + d["damper"]]
    assert lengths == [0.22, 0.22, None, 0.20, 0.20, None]
    assert tubdrum.load(shared).to_dict() == d
    stripped = tubdrum.Machine.from_dict(d)
    a, b = ref.matrices(100.0, 3.0), stripped.matrices(100.0, 3.0)
    for name in ("M", "G", "D", "A"):
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_hanging_is_the_reference_with_gravity(ref):
    """hanging.toml = reference.toml + [environment] gravity, without the lateral stand-in for the
    pendulum stiffness (the tension gives it)."""
    h = tubdrum.shipped_machine("hanging").to_dict()
    assert h.pop("environment") == {"gravity": 9.81}
    d = ref.to_dict()
    for e in d["spring"]:
        if "angle_deg" in e:
            e.pop("lateral_stiffness")
    h.pop("name"), d.pop("name")
    assert h == d


def test_load_file(tmp_path, ref):
    f = tmp_path / "m.toml"
    f.write_text(ref.to_toml())
    assert tubdrum.load(f).to_dict() == ref.to_dict()
    assert tubdrum.load(str(f)).name == ref.name


def test_rpm():
    assert tubdrum.rpm(60.0) == pytest.approx(2 * np.pi)
    np.testing.assert_allclose(tubdrum.rpm(np.array([30.0, 1200.0])), [np.pi, 40 * np.pi])


def test_reference_matrices_follow_model_md(ref):
    d = ref.to_dict()
    mat = ref.matrices(speed=tubdrum.rpm(1200.0), accel=3.0)
    m1, m2 = d["tub"]["mass"], d["drum"]["mass"]
    Ja, Jp = d["drum"]["inertia"]["transverse"], d["drum"]["inertia"]["polar"]
    J1 = np.diag(d["tub"]["inertia"])
    # d = 0 on the reference machine: M = diag(m1 + m2, …, J1 + diag(Ja, Jp, Ja))
    np.testing.assert_allclose(mat.M, np.diag([m1 + m2] * 3 + list(np.diag(J1) + [Ja, Jp, Ja])), rtol=1e-15)
    w = tubdrum.rpm(1200.0)
    G = np.zeros((6, 6))
    G[3, 5], G[5, 3] = -Jp * w, Jp * w
    np.testing.assert_allclose(mat.G, G, rtol=1e-15)
    A0 = ref.matrices().A
    K = np.zeros((6, 6))
    K[3, 5] = -Jp
    np.testing.assert_allclose(mat.A - A0, 3.0 * K, atol=1e-12)
    # A independently: Σ T(r)ᵀ K T(r) with K = k n nᵀ + k_lat (I − n nᵀ), built here from the file
    A = np.zeros((6, 6))
    for s in d["spring"]:
        r = np.array(s["attach"])
        if "components" in s:
            Ki = np.diag(s["components"])
        else:
            chi, phi = np.deg2rad(s["angle_deg"]), np.deg2rad(s.get("rotation_deg", 0.0))
            n = np.array([s.get("splay", 1.0) * np.cos(chi) * np.cos(phi), np.cos(chi) * np.sin(phi), np.sin(chi)])
            kl = s.get("lateral_stiffness", 0.0)
            Ki = s["stiffness"] * np.outer(n, n) + kl * (np.eye(3) - np.outer(n, n))
        T = np.hstack([np.eye(3), -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])])
        A += T.T @ Ki @ T
    np.testing.assert_allclose(A0, A, rtol=1e-12, atol=1e-9)


def test_reference_forcing(ref):
    w = 100.0
    F = ref.forcing(w)
    U = ref.to_dict()["unbalance"][0]["amount"]
    # static unbalance at y = 0 on the axis: F = U ω² (1, 0, i, 0, 0, 0)
    np.testing.assert_allclose(F, U * w**2 * np.array([1, 0, 1j, 0, 0, 0]), atol=1e-12)
    # drive reaction on β during a run-up
    q = ref.forcing_at(0.0, 10.0, 5.0)
    Jp = ref.to_dict()["drum"]["inertia"]["polar"]
    assert q[4] == pytest.approx(-Jp * 5.0)
    assert q[0] == pytest.approx(U * 100.0) and q[2] == pytest.approx(U * 5.0)


def test_undamped_modes_are_m_orthonormal(ref):
    um = ref.undamped_modes()
    mat = ref.matrices()
    S = um.shapes
    np.testing.assert_allclose(S.T @ mat.M @ S, np.eye(6), atol=1e-10)
    np.testing.assert_allclose(S.T @ mat.A @ S, np.diag(um.eigenvalues), atol=1e-8 * um.eigenvalues.max())
    assert np.all(np.diff(um.frequencies_hz) >= 0)
    assert not um.rigid_body.any()
    # a cross-check with SciPy's generalized symmetric solver
    scipy_linalg = pytest.importorskip("scipy.linalg")
    lam = scipy_linalg.eigh(mat.A, mat.M, eigvals_only=True)
    np.testing.assert_allclose(um.eigenvalues, np.sort(lam), rtol=1e-10)


def test_free_machine_has_rigid_body_modes_not_nan():
    m = tubdrum.Machine.from_dict({
        "tub": {"mass": 10.0, "inertia": [1.0, 1.0, 1.0]},
        "drum": {"mass": 0.0},
        "spring": [{"attach": [0.0, 0.0, 0.0], "components": [0.0, 0.0, 1000.0]}],
    })
    um = m.undamped_modes()
    assert np.isfinite(um.frequencies_hz).all()
    assert um.rigid_body.sum() == 5
    assert um.frequencies_hz[-1] == pytest.approx(np.sqrt(1000.0 / 10.0) / (2 * np.pi), rel=1e-12)


def test_with_changes_and_star(ref):
    m2 = ref.with_changes({"drum.center": 0.09, "spring[*].rotation_deg": 3.0})
    d = m2.to_dict()
    assert d["drum"]["center"] == 0.09
    assert [s.get("rotation_deg") for s in d["spring"][:2]] == [3.0, 3.0]
    # [*] leaves entries whose form has no such field alone: the bellows is given by components
    assert "rotation_deg" not in d["spring"][2]
    # the original is unchanged
    assert ref.to_dict()["drum"]["center"] == 0.0
    # the unbalance plane follows drum.center when its axial is left out
    assert m2.forcing(10.0)[3] == pytest.approx(0.09 * ref.forcing(10.0)[2])


def test_with_changes_star_errors_name_the_entry(ref):
    with pytest.raises(tubdrum.ScenarioError, match=r"^spring\[0\].angle_deg"):
        ref.with_changes({"spring[*].angle_deg": float("nan")})
    with pytest.raises(tubdrum.ScenarioError, match=r"applies to no entry"):
        ref.with_changes({"spring[*].anchor": [0, 0, 1]})
    # an explicit index still reaches an entry of another form, and is an error there
    with pytest.raises(tubdrum.ScenarioError, match=r"^spring\[2\]"):
        ref.with_changes({"spring[2].angle_deg": 60.0})


def test_with_changes_numpy_values(ref):
    m2 = ref.with_changes({"spring[0].attach": np.array([-0.2, 0.0, 0.22]), "drum.center": np.float64(0.01)})
    assert m2.to_dict()["spring"][0]["attach"] == [-0.2, 0.0, 0.22]


def test_matrices_bad_arguments(ref):
    for bad in (np.nan, np.inf, "fast", None):
        with pytest.raises(tubdrum.ArgumentError):
            ref.matrices(speed=bad)


def test_import_is_fast_and_draws_nothing():
    code = ("import time, sys; t=time.perf_counter(); import tubdrum; dt=time.perf_counter()-t; "
            "print(dt); assert 'matplotlib.pyplot' not in sys.modules")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert float(out.stdout.strip()) < 2.0  # generous: the promise (0.5 s) is benchmarked, not tested


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_random_machines_have_the_matrix_symmetries(seed):
    rng = np.random.default_rng(seed)
    d = random_machine_dict(rng)
    m = tubdrum.Machine.from_dict(d)
    assert tubdrum.Machine.from_dict(m.to_dict()).to_dict() == m.to_dict()
    mat = m.matrices(speed=float(rng.uniform(0, 200)))
    for a in (mat.M, mat.A, mat.D):
        np.testing.assert_array_equal(a, a.T)
    np.testing.assert_array_equal(mat.G, -mat.G.T)
    assert np.linalg.eigvalsh(mat.M).min() > 0
    assert np.linalg.eigvalsh(mat.A).min() > -1e-9 * np.abs(mat.A).max()
    assert np.linalg.eigvalsh(mat.D).min() > -1e-9 * max(np.abs(mat.D).max(), 1.0)

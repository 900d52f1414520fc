"""The linear analyses about the static equilibrium (gravity, preload): every path uses the same
linearisation, the gravity forcing has its closed form, and the steady state agrees with a long run
of the exact model at small amplitude (a second method)."""

import numpy as np
import pytest

import tubdrum


@pytest.fixture(scope="module")
def hanging():
    return tubdrum.shipped_machine("hanging")


def test_paper_model_has_no_geometric_stiffness():
    m = tubdrum.reference_machine()
    assert not m.has_static_load
    assert np.array_equal(m.matrices().A_geometric, np.zeros((6, 6)))
    st = m.static_equilibrium()
    assert np.array_equal(st.q, np.zeros(6)) and st.sag == 0.0


def test_sweep_and_monte_carlo_rebuild_the_equilibrium_per_variant(hanging):
    """A sweep over spring length (which moves q_s and the pendulum stiffness f/ℓ) equals the
    variants built one by one, and they differ from each other."""
    w = np.linspace(5.0, 130.0, 60)
    lengths = [0.2, 0.3, 0.4]
    sw = hanging.sweep({"spring[*].length": lengths}, w, output="front edge top", reduce="max")
    one = []
    for L in lengths:
        mv = hanging.with_changes({"spring[0].length": L, "spring[1].length": L})
        one.append(np.abs(mv.unbalance_response(w).at("front edge top")).max(axis=0))
    np.testing.assert_allclose(sw.values, np.array(one), rtol=1e-12)
    assert np.ptp(sw.values[:, 0]) > 1e-4  # the length matters under gravity


def test_gravity_forcing_is_the_unbalance_weight_moment(hanging):
    """F(ω) = ω²·F₁ + F_g with F_g = W·[0; U·e^{iφ}·(1, 0, i) × g_b]: at small tilt its β entry is
    U·g (the weight of the unbalance turning about the spin axis, reacted by the drive)."""
    U, g = 0.185, 9.81
    f1 = hanging.forcing(1.0)
    f2 = hanging.forcing(2.0)
    fg = (4.0 * f1 - f2) / 3.0  # eliminates the ω² part: (4(F₁ + F_g) − (4F₁ + F_g))/3 = F_g
    alpha_s = hanging.static_equilibrium().q[3]
    # g_b = Rᵀ(0, 0, −g) with R = Rx(α_s) (β_s = γ_s = 0 here): (0, −g sin α_s, −g cos α_s);
    # (1, 0, i) × g_b = (i g sin α_s, g cos α_s, −g sin α_s); W's angle block Eᵀ is the identity at β = γ = 0
    expect_beta = U * g * np.cos(alpha_s)
    assert abs(fg[4] - expect_beta) < 1e-12 * expect_beta
    assert abs(fg[3] - 1j * U * g * np.sin(alpha_s)) < 1e-12 * U * g
    assert np.all(np.abs(fg[:3]) < 1e-12)


def test_steady_state_matches_the_exact_model_at_small_amplitude(hanging):
    """Second method: with the unbalance scaled down 100× (element strain ≈ 1e-4), the exact model
    started on the linear steady-state orbit (q₀ = Re X, q̇₀ = Re(iωX) about q_s) stays on it: over
    5 s at constant speed the front edge matches Re(X·e^{iωt}) to 2e-3 of the amplitude. The
    dropped terms are of order ε ≈ 1e-4; the start differs from the exact orbit by as much, and the
    lightly damped 2.31 Hz mode (ζ = 0.007) keeps that small transient alive: measured 5.6e-4, so
    2e-3 is ~4× the measured difference, well below the 1 % a wrong linearisation (a missing U·g moment is 1.2 %
    of the forcing at 180 rpm: g/ω²) would give."""
    d = hanging.to_dict()
    d["unbalance"][0]["amount"] = 0.00185
    m = tubdrum.Machine.from_dict(d)
    w = 2 * np.pi * 3.0  # 180 rpm
    r = m.unbalance_response([w])
    Xq = r.q[0]
    X = r.at("front edge top")[0]
    te = np.linspace(0.0, 5.0, 2001)
    tr = m.simulate(tubdrum.Profile.constant(w), 5.0, t_eval=te, model="nonlinear", rtol=1e-10,
                    q0=np.real(Xq), qdot0=np.real(1j * w * Xq))
    u = tr.vibration_at("front edge top")
    lin = np.real(np.outer(np.exp(1j * w * te), X))
    err = np.abs(u - lin).max() / np.abs(lin).max()
    assert err < 2e-3, err


def test_audit_and_campbell_run_about_the_equilibrium(hanging):
    au = hanging.audit()
    assert len(au.rules) >= 5
    cb = hanging.campbell(np.linspace(0.0, tubdrum.rpm(1200), 401))
    crit = np.asarray(cb.critical_speeds)
    # the first critical speed near the lowest natural frequency about q_s (1.09 Hz = 65 rpm)
    assert abs(crit.min() * 30 / np.pi - 60 * hanging.undamped_modes().frequencies_hz[0]) < 5.0

"""Every linear result's `.at` is the linear output map of the point: T(r)·q = u + ψ × r in the
paper's model, and about a static equilibrium the derivative ∂p/∂q of the exact point position
there, checked here by central differences of the exact kinematics (the nonlinear model's
`point_motion`) around q_s."""

import numpy as np

import tubdrum


def _fd_map(machine, point, eps=1e-7):
    """∂p/∂q at q_s by central differences of the exact point position p(a) (3, 6)."""
    qs = machine.static_equilibrium().q
    native = machine._native
    cols = []
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = eps
        plus = native.point_motion(np.ascontiguousarray((qs + dq)[None, :]), list(point))[0]
        minus = native.point_motion(np.ascontiguousarray((qs - dq)[None, :]), list(point))[0]
        cols.append((plus - minus) / (2 * eps))
    return np.stack(cols, axis=1)


def test_hanging_steady_state_point_motion_is_the_exact_derivative_at_rest():
    m = tubdrum.shipped_machine("hanging")
    p = m.probes["front edge top"]
    r = m.unbalance_response(np.linspace(1.0, 130.0, 50))
    want = r.q @ _fd_map(m, p).T
    got = r.at("front edge top")
    assert np.max(np.abs(got - want)) <= 1e-7 * np.max(np.abs(want))
    # and it is not the small-motion T(r): the tub hangs tilted, so the two differ measurably
    small = r.q[:, :3] + np.cross(r.q[:, 3:], p[None, :])
    assert np.max(np.abs(small - want)) > 1e-6 * np.max(np.abs(want))


def test_paper_model_point_motion_is_t_of_r():
    m = tubdrum.reference_machine()
    p = np.array([0.1, -0.2, 0.3])
    r = m.unbalance_response(np.linspace(1.0, 130.0, 50))
    T = np.hstack([np.eye(3), -np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])])
    np.testing.assert_allclose(r.at(p), r.q @ T.T, rtol=0, atol=1e-15 * np.max(np.abs(r.q)))
    tr = m.simulate(tubdrum.Profile.ramp(1.0, 60.0), 1.0, model="linear")
    np.testing.assert_allclose(tr.at(p), tr.q @ T.T, rtol=0, atol=1e-15 * np.max(np.abs(tr.q)))
    np.testing.assert_allclose(tr.velocity_at(p), tr.qdot @ T.T, rtol=0, atol=1e-15 * np.max(np.abs(tr.qdot)))
